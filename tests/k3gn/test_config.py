"""k3gn.toml loading: defaults from the brief, partial overrides, errors that name key and value."""

from __future__ import annotations

import pytest

from model.errors import ParameterError
from sensors.k3gn import load_config


def test_default_scaling_is_4_20_ma_to_0_30_kmh_with_one_decimal(config):
    sc = config.scaling
    assert (sc.input_1, sc.display_1, sc.input_2, sc.display_2) == (4e-3, 0.0, 20e-3, 30.0)
    assert sc.decimal_point == 1
    assert (config.display.minimum, config.display.maximum) == (-19999, 99999)


def test_default_compoway_framing_is_9600_7e2_unit_1(config):
    comms = config.comms
    assert (comms.protocol, comms.unit, comms.baud) == ("compoway", 1, 9600)
    framing = comms.framing("compoway")
    assert (framing.data_bits, framing.parity, framing.stop_bits) == (7, "E", 2)
    assert framing.bits_per_character == 11
    assert comms.framing("modbus").bits_per_character == 11  # 8E1


def test_shipped_variable_map_is_the_unconfirmed_k3hb_proxy(config):
    vmap = config.variable_map
    assert vmap.name == "K3HB-proxy" and vmap.confirmed is False
    assert [(v.name, v.address) for v in vmap.variables if v.var_type == 0xC0] == [
        ("version", 0),
        ("status", 1),
        ("present_value", 2),
        ("maximum", 3),
        ("minimum", 4),
    ]


def test_partial_file_overrides_only_its_keys(tmp_path):
    path = tmp_path / "mine.toml"
    path.write_text("[scaling]\ndecimal_point = 2\n[comms]\nunit = 7\n")
    cfg = load_config(path)
    assert cfg.scaling.decimal_point == 2 and cfg.comms.unit == 7
    assert cfg.scaling.display_2 == 30.0 and cfg.comms.baud == 9600


@pytest.mark.parametrize(
    ("text", "named"),
    [
        ("[scaling]\ndecimal_point = 5\n", "scaling.decimal_point = 5"),
        ("[comms]\nprotocol = 'profibus'\n", "comms.protocol = 'profibus'"),
        ("[comms]\nunit = 100\n", "comms.unit = 100"),
        ("[sampling]\naveraging_samples = 0\n", "sampling.averaging_samples = 0"),
        ("[sampling]\nperiod_s = 'fast'\n", "sampling.period_s = 'fast'"),
        ("[scaling]\nspeling = 1\n", "scaling.speling = 1"),
        ("[identity]\nmodel = 'K3GN-NDC-FLK-XYZ'\n", "identity.model = 'K3GN-NDC-FLK-XYZ'"),
        ("[comms.modbus]\ndata_bits = 7\n", "comms.modbus.data_bits = 7"),
        ("[conditioner]\noutput = 'voltage'\n", "conditioner.output = 'voltage'"),
        ("[operation_commands]\nlaunch = 9\n", "operation_commands.launch = 9"),
        ("[scaling]\ninput_2 = 0.004\n", "scaling.input_2 = 0.004"),
        ("[comms]\nsend_wait_s = nan\n", "comms.send_wait_s = nan: must be a finite number"),
        ("[comms]\nsend_wait_s = 0.1\n", "comms.send_wait_s = 0.1: must be <= 0.099 s"),
        ("[sampling]\nperiod_s = inf\n", "sampling.period_s = inf: must be a finite number"),
        ("[demo]\nperiod_s = 1e-300\n", "demo.period_s = 1e-300: must be >= 0.001 s"),
        ("[comparator]\nhigh = 1e300\n", "comparator.high = 1e+300: must be <= 99999 km/h"),
        ("[modbus_exceptions]\nxyz1 = 3\n", "modbus_exceptions.xyz1 = 'xyz1': must match pattern"),
        ("[status_bits]\noutput_h = 0\n", "bit positions must differ"),
        ("scaling = 3\n", "scaling = 3: must be a valid dictionary"),
    ],
)
def test_bad_config_names_key_and_value(tmp_path, text, named):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ParameterError) as err:
        load_config(path)
    assert str(err.value).startswith(f"k3gn config {str(path)!r}: ") and named in str(err.value)
    assert "\n" not in str(err.value)


def test_variable_map_without_present_value_is_refused(tmp_path):
    path = tmp_path / "map.toml"
    path.write_text(
        "[variable_map]\nvariables = [\n"
        " { name = 'status', type = 0xC0, address = 1, access = 'r', area = 0 },\n"
        " { name = 'decimal_point', type = 0xC4, address = 13, access = 'rw', area = 1 },\n]\n"
    )
    with pytest.raises(ParameterError, match="present_value"):
        load_config(path)


def test_measurements_cannot_be_mapped_writable(tmp_path):
    path = tmp_path / "map.toml"
    path.write_text(
        "[variable_map]\nvariables = [\n"
        " { name = 'present_value', type = 0xC0, address = 2, access = 'rw', area = 0 },\n]\n"
    )
    with pytest.raises(ParameterError, match=r"variables\[0\]\.access = 'rw'"):
        load_config(path)


def test_not_toml_is_a_parameter_error(tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text("[scaling\n")
    with pytest.raises(ParameterError, match=r"broken\.toml"):
        load_config(path)
