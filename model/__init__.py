"""The papers' terramechanics model of the LGP-30 on Sepang peat (pure, vectorised, SI units)."""
