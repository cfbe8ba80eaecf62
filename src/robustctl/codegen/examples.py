"""One closed loop per chapter controller: the step-API replay, the C golden-vector tests, the step
latency benchmark and `robustctl codegen --example` use them."""
import math

import numpy as np
from robustctl.actuators.sja import SjaArrays
from robustctl.controllers.rise_quadrotor import RiseQuadrotor
from robustctl.controllers.monitoring_switch import MonitoringSwitch
from robustctl.controllers.nussbaum import Nussbaum
from robustctl.controllers.pid_quadrotor import PidQuadrotor
from robustctl.controllers.rise_sja import RiseSja
from robustctl.controllers.sequential_smc_cartpole import SequentialSmcCartPole
from robustctl.controllers.smc_quadrotor import SmcQuadrotor
from robustctl.controllers.srsmc import SelfReconfiguringSMC
from robustctl.plants import aircraft_standin as ac
from robustctl.controllers.rise import Rise
from robustctl.controllers.smc import SlidingMode
from robustctl.plants.cartpole import CartPole
from robustctl.plants.double_integrator import DoubleIntegrator
from robustctl.references.ramp_sine import RampSine
from robustctl.plants.quadrotor import Quadrotor
from robustctl.plants.switching_direction import SwitchingDirection
from robustctl.references.ramp_sine import quadrotor_trajectory
from robustctl.references.reference_model import ReferenceModel

Q0 = [0.0, 0.1, 0.1, 0.1, 0.0, 0.0, 0.0, 0.0]
CASES = {
    "sequential SMC (Ch. 3)": lambda: dict(plant=CartPole(), controller=SequentialSmcCartPole(),
                                           x0=[0.725, 0.715, math.radians(-3.61), math.radians(-11.75)]),
    "PID (Ch. 4 baseline)": lambda: dict(plant=Quadrotor(b=(0.8, 0.5, 0.7, 0.6)), controller=PidQuadrotor(), x0=Q0,
                                         reference=quadrotor_trajectory()),
    "sign SMC (Ch. 4 baseline)": lambda: dict(plant=Quadrotor(b=(0.8, 0.5, 0.7, 0.6)), controller=SmcQuadrotor(),
                                              x0=Q0, reference=quadrotor_trajectory()),
    "RISE + SJA inverse (Ch. 5)": lambda: dict(plant=ac.aircraft(), controller=RiseSja(Omega_hat=tuple(map(tuple, ac.B))),
                                               x0=[0.1, -0.1, 0.05], actuator=SjaArrays(),
                                               reference=ReferenceModel(Am=tuple(map(tuple, ac.AM)), Bm=tuple(ac.BM),
                                                                        delta=np.sin, t_final=1.0)),
    "SR-SMC (Ch. 6)": lambda: dict(plant=SwitchingDirection(flip_times=(0.1,)), controller=SelfReconfiguringSMC(
        M0=(3.0,), lam=(0.5,), eps=(0.05,)), x0=[2.0]),
    "Nussbaum (Ch. 6 baseline)": lambda: dict(plant=SwitchingDirection(b0=-1.0), controller=Nussbaum(), x0=[1.0]),
    "monitoring switch (Ch. 6 baseline)": lambda: dict(plant=SwitchingDirection(b0=-1.0),
                                                       controller=MonitoringSwitch(), x0=[1.0]),
    "RISE (Ch. 2)": lambda: dict(plant=DoubleIntegrator(b=2.0, c=0.5), controller=Rise(beta=(4.0,)), x0=[0.5, 0.0],
                                 reference=RampSine(offset=(0.0,), amplitude=(1.0,), omega=(1.0,))),
    "sliding mode (Ch. 2)": lambda: dict(plant=DoubleIntegrator(), controller=SlidingMode(k=2.0), x0=[1.0, 0.0]),
    "RISE (Ch. 4)": lambda: dict(plant=Quadrotor(b=(0.8, 0.5, 0.7, 0.6)), controller=RiseQuadrotor(), x0=Q0,
                                 reference=quadrotor_trajectory()),
}


def record(name, t_final=0.3, Ts=1e-3):
    """(case, result, references) of a recorded engine run of case ``name``."""
    import robustctl as rc
    case = CASES[name]()
    res = rc.simulate(case["plant"], case["controller"], case["x0"], t_final=t_final, Ts=Ts,
                      reference=case.get("reference"), actuator=case.get("actuator"))
    r = res.r[0] if res.r.shape[2] else np.zeros((res.t.size, 0))
    return case, res, r
