"""Planar two-link arm: "
"six laws to a joint set point, gravity and coupling unknown (:mod:`robustctl.plants.two_link_arm`)."""
from __future__ import annotations

from ..plants.two_link_arm import TwoLinkArm
from .compare import channel_laws, compare, setups
from .scenario import scenario


def build(p: dict) -> dict:
    arm = TwoLinkArm(**p["plant"])
    return setups(arm, channel_laws(p, arm.channel_model(p["nominal_q2"])), p)


def run(p: dict, seed: int):
    return compare(build(p), p, seed, title="Two-link arm: q -> set point", input_label="tau1 [N m]")


SCENARIO = scenario("gallery-two-link-arm", "Sliding-mode laws on a two-link arm",
                    "two-link arm to a joint set point, gravity unknown: "
                    "sign, boundary layer, super-twisting, nonsingular terminal, linear, unit-vector STA; +-30 % MC",
                    run, builder=build, quick={"n_samples": 50})
