"""DC motor with Coulomb friction: sixteen laws to a position set point (:mod:`robustctl.plants.dc_motor`)."""
from __future__ import annotations

from ..plants.dc_motor import DCMotorFriction
from .compare import channel_laws, compare, setups
from .scenario import scenario


def build(p: dict) -> dict:
    motor = DCMotorFriction(**p["plant"])
    cm = motor.channel_model()
    return setups(motor, channel_laws(p, dict(A_v=[[cm["a_v"]]], B_nominal=((cm["b"],),)),
                                      dict(a_v=(cm["a_v"],), b=(cm["b"],))), p)


def run(p: dict, seed: int):
    return compare(build(p), p, seed, title="DC motor with Coulomb friction: theta -> 1 rad", input_label="i [A]")


SCENARIO = scenario("gallery-dc-motor", "Sliding-mode laws on a DC motor with Coulomb friction",
                    "DC motor with Coulomb friction to 1 rad: "
                    "sign, boundary layer, super-twisting, nonsingular terminal, linear and the laws of issue 33 "
                    "(adaptive, event-triggered, CTA, GSTA, implicit STA, r = 2 HOSM, STA on SM observers); +-30 % MC",
                    run, builder=build, quick={"n_samples": 50})
