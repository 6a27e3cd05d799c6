"""How the papers' model is read: every ambiguity or misprint of P2 (model-notes A1-A30) as a named option.

A :class:`Reading` is a frozen set of choices; the defaults are the "primary reading" documented in
``docs/model.md`` (each default's reason is given next to it below). Unknown values raise
:class:`~model.errors.ParameterError` naming the option and the value.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

from model.errors import ParameterError

#: allowed values of each string option; the first is the default
OPTIONS: dict[str, tuple[str, ...]] = {
    "dh_mode": ("paper", "wong"),
    "exit_mode": ("geometric", "printed"),
    "x_mode": ("half", "full", "entry"),
    "kinematic": ("eq20", "eq21"),
    "sinkage": ("eq2", "eq28"),
    "w_bc": ("corrected", "corrected_mm", "exact", "printed"),
    "shear": ("wong_peaked", "janosi"),
    "traction": ("eq31", "eq29"),
    "sigma_load": ("patch", "vehicle"),
    "rh_constants": ("printed", "wong"),
}


@dataclass(frozen=True)
class Reading:
    """One reading of P2's model; every field is an option with a documented default.

    Parameters
    ----------
    dh_mode : {'paper', 'wong'}, default 'paper'
        Eq 1's D_h. ``"paper"`` BH/(B+H) as printed (the model under test, A1);
        ``"wong"`` 2BH/(B+H), the hydraulic diameter 4A/perimeter of Wong et al. (1982).
    exit_mode : {'geometric', 'printed'}, default 'geometric'
        Eq 13's exit angle. ``"geometric"`` asin(H/D), as Eq 21 substitutes it and as the
        geometry of the flat gives it (A11); ``"printed"`` asin(H/(2D)).
    x_mode : {'half', 'full', 'entry'}, default 'half'
        Which x of Eqs 15-17 sets L_t = H/2 + x and phi_1 in Eq 31 (A23). ``"half"`` Eq 16
        (z = z0/2, the branch of Eq 20, which the paper uses); ``"full"`` Eq 17 (z = z0, x = H/2);
        ``"entry"`` Eq 15 at z = 0 (the entry point at the surface).
    kinematic : {'eq20', 'eq21'}, default 'eq20'
        The kinematic slip reported. ``"eq20"`` (z = z0/2, the only one that depends on
        sinkage, Sect 3.1); ``"eq21"`` (z = z0).
    sinkage : {'eq2', 'eq28'}, default 'eq2'
        ``"eq2"`` z0 from Eq 2 with P_vc = W_s/(BH) (A3, A19: the paper's sinkage equation);
        ``"eq28"`` z0 from the vertical equilibrium W_s = B H p_g(z0) + W_BC(z0) (beyond the paper).
    w_bc : {'corrected', 'corrected_mm', 'exact', 'printed'}, default 'corrected'
        Eq 22's load on the arc BC. ``"corrected"`` Eq 27 with the sign and exponent fixed,
        k_p only as Eq 26 keeps it (A17, A18); ``"corrected_mm"`` Eq 25 closed form with the m_m
        term (B restored, A16); ``"exact"`` Eq 22 over the exact Eq 15 arc (no term dropped);
        ``"printed"`` Eq 27 as printed (negative for every physical input, kept to show it).
    shear : {'wong_peaked', 'janosi'}, default 'wong_peaked'
        ``"wong_peaked"`` Eq 29's tau = tau_max (j/K) exp(1 - j/K) as printed (A20);
        ``"janosi"`` Janosi-Hanamoto tau = tau_max (1 - exp(-j/K)) (beyond the paper).
    traction : {'eq31', 'eq29'}, default 'eq31'
        ``"eq31"`` as printed, divided by sin(phi_1) (A21); ``"eq29"`` the shear integral
        of one patch without 1/sin(phi_1) (a horizontal force).
    sigma_load : {'patch', 'vehicle'}, default 'patch'
        Eq 31's sigma = W/A_t. ``"patch"`` the load of that patch (A22; A_t is one
        patch's area); ``"vehicle"`` the whole vehicle weight, as the text literally says.
    rh_constants : {'printed', 'wong'}, default 'printed'
        Eq 35's constants. ``"printed"`` 3.58 and 0.035 (A26); ``"wong"`` 3.581, 0.0349.
    n_share : int, default 4
        Number of equal contact patches sharing the load (A6): 4 tyres, CG at mid wheel base
        (P1: "C.G was placed at the mid point of the wheel base"); every patch is driven, so the
        vehicle's tractive force is n_share times a patch's.
    n_ruts : int, default 2
        Ruts counted in Eqs 32-34 (the printed "2B"): the rear wheels run in the front ruts.
    critical_sinkage_m : float, default 0.10
        z [m] at which Eq 1 gives the terrain's normal ground pressure (A4, A5:
        100 mm in the assumptions, 0.12 m in Sect 3.1; 0.10 m by default).

    Raises
    ------
    ParameterError
        If an option has an unknown value, n_share or n_ruts is not an integer >= 1, or
        critical_sinkage_m is not > 0.
    """

    dh_mode: str = "paper"
    exit_mode: str = "geometric"
    x_mode: str = "half"
    kinematic: str = "eq20"
    sinkage: str = "eq2"
    w_bc: str = "corrected"
    shear: str = "wong_peaked"
    traction: str = "eq31"
    sigma_load: str = "patch"
    rh_constants: str = "printed"
    n_share: int = 4
    n_ruts: int = 2
    critical_sinkage_m: float = 0.10

    def __post_init__(self) -> None:
        for name, allowed in OPTIONS.items():
            value = getattr(self, name)
            if value not in allowed:
                raise ParameterError(
                    f"{name}: unknown value {value!r} (expected one of {', '.join(allowed)})"
                )
        for name in ("n_share", "n_ruts"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ParameterError(f"{name}: must be an integer >= 1, got {value!r}")
        if not self.critical_sinkage_m > 0:
            raise ParameterError(f"critical_sinkage_m: must be > 0 m, got {self.critical_sinkage_m!r}")

    def as_dict(self) -> dict[str, str | int | float]:
        """The options by name (for JSON output).

        Returns
        -------
        dict
            Each field's name and value.
        """
        return {f.name: getattr(self, f.name) for f in fields(self)}


#: the primary reading (all defaults)
PRIMARY = Reading()
