"""The threat model names its options from their one declaration (issue 22): no second table."""

import pytest

from skyloc.cli.secure import THREAT_OPTS
from skyloc.exceptions import ParameterError
from skyloc.planning import params
from skyloc.secure.threat import CLI_OPTIONS, FIELD, THREAT_PARAMS, threat_model


def test_the_threat_parameters_are_the_declared_ones():
    assert [p.name for p in THREAT_PARAMS] == ["eps_s", "node_height_max", "gamma_d", "gamma_h", "distance_reduction"]
    for p in THREAT_PARAMS:  # the list of every declaration holds the same objects
        assert getattr(params, p.name.upper()) is p
        assert CLI_OPTIONS[p.name] == (p.option, *p.aliases)


def test_the_secure_options_are_generated_from_the_same_declarations():
    infos = {o.name: o.annotation.__metadata__[0] for o in THREAT_OPTS}
    for p in THREAT_PARAMS:  # typer keeps the first spelling as the default, the others as param_decls
        info = infos[p.name]
        assert (info.default, *info.param_decls) == (p.option, *p.aliases)


@pytest.mark.parametrize("p", THREAT_PARAMS, ids=lambda p: p.name)
def test_a_message_names_the_declared_option(p):
    with pytest.raises(ParameterError, match=f"^{p.option} must be"):
        threat_model("field", **{p.name: -1.0})


def test_the_altitude_message_names_the_declared_option():
    with pytest.raises(ParameterError, match=f"lower {params.NODE_HEIGHT_MAX.option}"):
        FIELD.check_altitude(2.0)

