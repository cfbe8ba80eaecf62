"""Chattering with the actuator in the loop: the limit cycle of a switched law behind linear actuator dynamics.

A sliding-mode law switches on sigma; behind an actuator (and the sample-and-hold of a sampled law) the
loop ``sigma = -W(s) u`` keeps a periodic motion, the chattering, instead of an ideal sliding mode. Two
frequency-domain predictions of its amplitude and frequency:

* the describing function (DF), approximate (the first harmonic only): :func:`relay_df` for the ideal
  relay ``u = -k sgn(sigma)``, :func:`saturation_df` for the boundary-layer law ``u = -k sat(sigma / phi)``,
  :func:`super_twisting_df` for ``u = -k1 |sigma|^(1/2) sgn(sigma) + v, v' = -k2 sgn(sigma)``;
* Boiko's locus of a perturbed relay system (LPRS), exact for the relay: :func:`lprs` and
  :func:`relay_lprs` (with an optional constant bias of the relay's output: a drift the law must cancel).

The loop (:class:`Loop`) is the plant's linear part seen from the switching variable (``plant``: for a
relative-degree-1 sigma typically ``b / s``), in series with an actuator (:func:`first_order_actuator`
``1 / (tau s + 1)``, :func:`second_order_actuator` ``wn^2 / (s^2 + 2 zeta wn s + wn^2)``, or any transfer
function) and a pure delay ``e^(-s theta)``. A law sampled every Ts behind a zero-order hold acts, for these
predictions, like a delay of ``Ts / 2`` (:func:`sampling_delay`; exact for a relay on an integrator, whose
sampled cycle switches every sample with amplitude ``b k Ts / 2``). :func:`measure_cycle` reads amplitude and
frequency off a simulated sigma, to compare.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._validate import fail, finite, positive, positive_int

#: DF constant of ``|x|^(1/2) sgn(x)``: N(a) = C a^(-1/2), C = 2 Gamma(5/4) / (sqrt(pi) Gamma(7/4)) = 1.1128...
SQRT_DF = 2.0 * math.gamma(1.25) / (math.sqrt(math.pi) * math.gamma(1.75))


def _tf(field, sys):
    """A SISO ``control.TransferFunction`` from one, from any python-control LTI model, or from ``(num, den)``."""
    import control
    if isinstance(sys, control.TransferFunction):
        tf = sys
    elif isinstance(sys, control.LTI):
        tf = control.ss2tf(sys) if isinstance(sys, control.StateSpace) else control.tf(sys)
    elif isinstance(sys, (tuple, list)) and len(sys) == 2:
        try:
            tf = control.tf(np.atleast_1d(np.asarray(sys[0], float)), np.atleast_1d(np.asarray(sys[1], float)))
        except (ValueError, TypeError) as err:
            fail(field, sys, f"is not a transfer function (num, den): {err}", "give (num, den) coefficient lists, "
                 "highest power first, or a control.TransferFunction")
    else:
        fail(field, sys, "is not a transfer function", "give a control.TransferFunction or (num, den) coefficient "
             "lists, highest power first, e.g. ([1.0], [1.0, 0.0]) for 1/s")
    if tf.ninputs != 1 or tf.noutputs != 1:
        fail(field, sys, f"has {tf.ninputs} inputs and {tf.noutputs} outputs", "give one SISO loop per channel")
    if not tf.isctime(strict=False):
        fail(field, sys, "is discrete-time", "give the continuous-time model; a sampled law enters as the delay "
             "sampling_delay(Ts)")
    num, den = np.asarray(tf.num[0][0], float), np.asarray(tf.den[0][0], float)
    if np.trim_zeros(num, "f").size > np.trim_zeros(den, "f").size:
        fail(field, sys, "is improper (more zeros than poles)", "give a proper transfer function")
    return tf


def first_order_actuator(tau):
    """The first-order actuator ``1 / (tau s + 1)`` as a ``control.TransferFunction``.

    Parameters
    ----------
    tau : float
        Time constant [s]; > 0.

    Returns
    -------
    control.TransferFunction
        Unit DC gain.

    Examples
    --------
    >>> from robustctl.analysis.limit_cycle import first_order_actuator
    >>> abs(complex(first_order_actuator(0.01)(100j)))**2                  # |W|^2 = 1/2 at 1/tau
    0.5000000000000001
    """
    import control
    return control.tf([1.0], [positive("tau", tau), 1.0])


def second_order_actuator(wn, zeta):
    """The second-order actuator ``wn^2 / (s^2 + 2 zeta wn s + wn^2)`` as a ``control.TransferFunction``.

    Parameters
    ----------
    wn : float
        Natural frequency [rad/s]; > 0.
    zeta : float
        Damping ratio [-]; > 0.

    Returns
    -------
    control.TransferFunction
        Unit DC gain.

    Examples
    --------
    >>> from robustctl.analysis.limit_cycle import second_order_actuator
    >>> complex(second_order_actuator(200.0, 0.5)(200j))                   # -90 deg, 1 / (2 zeta) at wn
    -1j
    """
    import control
    wn, zeta = positive("wn", wn), positive("zeta", zeta)
    return control.tf([wn ** 2], [1.0, 2.0 * zeta * wn, wn ** 2])


def sampling_delay(Ts: float) -> float:
    """The delay ``Ts / 2`` that stands, in these predictions, for a law sampled every ``Ts`` behind a zero-order hold.

    Parameters
    ----------
    Ts : float
        Sample period [s]; > 0.

    Returns
    -------
    float
        ``Ts / 2`` [s].

    Notes
    -----
    The hold's frequency response is ``e^(-s Ts/2) sin(w Ts/2) / (w Ts/2)``: a delay of half a period, with a
    gain near 1 below the sampling rate. Exact for a relay on an integrator (period ``2 Ts``, amplitude
    ``b k Ts / 2`` both ways); for a cycle of ``N`` samples its frequency is in fact quantised to
    ``2 pi / (N Ts)``.

    Examples
    --------
    >>> from robustctl.analysis.limit_cycle import sampling_delay
    >>> sampling_delay(1e-4)
    5e-05
    """
    return 0.5 * positive("Ts", Ts)


@dataclass(frozen=True)
class Loop:
    """The linear part of a switched loop: ``W(s) = plant(s) actuator(s) e^(-s delay)``, from the law's command
    to the switching variable sigma.

    Parameters
    ----------
    plant : control.TransferFunction or tuple
        The plant seen from sigma: a python-control model or ``(num, den)`` (highest power first); for a
        relative-degree-1 sigma with ``sigma' = b u + ...``, ``([b], [1, 0])``.
    actuator : control.TransferFunction or tuple, optional
        The actuator (:func:`first_order_actuator`, :func:`second_order_actuator`); ``None``: ideal.
    delay : float
        A pure delay [s] (:func:`sampling_delay` for a sampled law); >= 0.

    Examples
    --------
    >>> from robustctl.analysis.limit_cycle import Loop, first_order_actuator
    >>> W = Loop(([2.0], [1.0, 0.0]), first_order_actuator(0.01), delay=5e-5)
    >>> w = W.response([100.0])[0]
    >>> round(float(abs(w)), 6), round(float(np.degrees(np.angle(w))), 3)  # 2/100/sqrt(2); -90 - 45 - 0.286 deg
    (0.014142, -135.286)
    """

    plant: object
    actuator: object = None
    delay: float = 0.0

    def __post_init__(self):
        _tf("plant", self.plant)
        if self.actuator is not None:
            _tf("actuator", self.actuator)
        positive("delay", self.delay, strict=False)

    @property
    def transfer_function(self):
        """``plant * actuator`` (without the delay), a ``control.TransferFunction``."""
        tf = _tf("plant", self.plant)
        return tf if self.actuator is None else tf * _tf("actuator", self.actuator)

    @property
    def integrators(self) -> int:
        """The number of poles at s = 0 of :attr:`transfer_function`."""
        den = np.trim_zeros(np.asarray(self.transfer_function.den[0][0], float), "f")
        return int(den.size - np.trim_zeros(den, "b").size)

    def response(self, omega) -> np.ndarray:
        """``W(j omega)`` for frequencies ``omega`` [rad/s], the delay included, as complex (shape of ``omega``)."""
        omega = np.asarray(omega, float)
        tf = self.transfer_function
        num, den = np.asarray(tf.num[0][0], float), np.asarray(tf.den[0][0], float)
        s = 1j * omega
        return np.polyval(num, s) / np.polyval(den, s) * np.exp(-s * self.delay)

    def phase_crossover(self, omega_range=None) -> float:
        """The lowest frequency [rad/s] where ``W(j omega)`` crosses the negative real axis (phase -180 deg), or
        ``inf`` where it does not within ``omega_range`` (default: 1e-3 to 1e4 times the loop's corner
        frequencies, or 1 / delay)."""
        return _first_root(lambda w: self.response(w).imag, self._grid(omega_range),
                           keep=lambda w: self.response(w).real < 0)

    def _grid(self, omega_range=None, n=4000):
        if omega_range is None:
            tf = self.transfer_function
            p = np.abs(np.concatenate([tf.poles(), tf.zeros()]))
            p = p[p > 0]
            lo = (p.min() if p.size else 1.0) * 1e-3
            hi = max(p.max() if p.size else 1.0, 1.0 / self.delay if self.delay > 0 else 0.0) * 1e4
            if self.delay > 0:
                lo = min(lo, 1e-3 / self.delay)
            omega_range = (lo, hi)
        lo, hi = (positive("omega_range", v) for v in omega_range)
        if not hi > lo:
            fail("omega_range", omega_range, "is not an increasing pair", "give (omega_low, omega_high) [rad/s]")
        return np.geomspace(lo, hi, n)


def _first_root(f, grid, keep=None):
    """The lowest root of ``f`` on ``grid`` (a sign change, refined by brentq) where ``keep`` holds; ``inf`` if none."""
    from scipy.optimize import brentq
    v = f(grid)
    ok = np.ones(grid.size, bool) if keep is None else keep(grid)
    change = np.flatnonzero((np.sign(v[:-1]) != np.sign(v[1:])) & ok[:-1] & ok[1:] & np.isfinite(v[:-1])
                            & np.isfinite(v[1:]))
    for i in change:
        if v[i] == 0.0:
            return float(grid[i])
        r = brentq(lambda w: float(f(np.array([w]))[0]), grid[i], grid[i + 1], xtol=1e-14, rtol=1e-13)
        return float(r)
    return math.inf


@dataclass(frozen=True)
class LimitCycle:
    """A predicted (or measured) chattering cycle of sigma.

    Parameters
    ----------
    law : str
        ``"relay"``, ``"saturation"`` or ``"super-twisting"``.
    method : str
        ``"DF"`` (describing function), ``"LPRS"`` (Boiko's locus, exact for the relay) or ``"measured"``.
    exists : bool
        Whether a cycle is predicted; ``False``: sigma slides (ideal relay without phase crossover, a
        boundary layer whose linear loop is stable), amplitude 0.
    amplitude : float
        Half the peak-to-peak of sigma [units of sigma].
    frequency : float
        Angular frequency [rad/s] (``inf`` where no cycle exists and the relay's frequency grows without bound).
    sigma_max, sigma_min : float
        Largest and smallest sigma over the cycle [units of sigma] (``+-amplitude`` for a symmetric cycle).
    """

    law: str
    method: str
    exists: bool
    amplitude: float
    frequency: float
    sigma_max: float
    sigma_min: float

    @property
    def period(self) -> float:
        """``2 pi / frequency`` [s]."""
        return 2.0 * math.pi / self.frequency

    @property
    def excursion(self) -> float:
        """``max(sigma_max, -sigma_min)``: how far sigma leaves the switching point [units of sigma]."""
        return max(self.sigma_max, -self.sigma_min)


def _none(law, method, omega=math.inf):
    return LimitCycle(law, method, False, 0.0, omega, 0.0, 0.0)


def _symmetric(law, method, a, omega):
    return LimitCycle(law, method, True, float(a), float(omega), float(a), -float(a))


def relay_df_gain(a, k):
    """Describing function of the ideal relay ``k sgn(x)``: ``N(a) = 4 k / (pi a)``.

    Parameters
    ----------
    a : array_like
        Amplitude of the sinusoid at its input [units of x]; > 0.
    k : float
        Relay amplitude [units of u].

    Returns
    -------
    numpy.ndarray
        N(a) [units of u per unit of x].

    References
    ----------
    Gelb & Vander Velde (1968), *Multiple-Input Describing Functions and Nonlinear System Design*, Chapter 2.

    Examples
    --------
    >>> from robustctl.analysis.limit_cycle import relay_df_gain
    >>> float(relay_df_gain(4.0 / np.pi, 2.0))
    2.0
    """
    return 4.0 * k / (np.pi * np.asarray(a, float))


def saturation_df_gain(a, k, phi):
    """Describing function of ``k sat(x / phi)``.

    Parameters
    ----------
    a : array_like
        Amplitude at the input [units of x]; > 0.
    k : float
        Saturation level [units of u].
    phi : float
        Boundary-layer width [units of x].

    Returns
    -------
    numpy.ndarray
        ``N(a) = k / phi`` for ``a <= phi``, else ``(2 k / (pi phi)) (asin(phi / a) + (phi / a) sqrt(1 - (phi / a)^2))``.

    References
    ----------
    Gelb & Vander Velde (1968), Chapter 2 (the saturation).

    Examples
    --------
    >>> from robustctl.analysis.limit_cycle import saturation_df_gain
    >>> float(saturation_df_gain(0.5, 2.0, 1.0)), round(float(saturation_df_gain(1e6, 2.0, 1.0) * 1e6 * np.pi / 4), 6)
    (2.0, 2.0)
    """
    a = np.asarray(a, float)
    r = np.minimum(1.0, phi / a)
    return np.where(a <= phi, k / phi, 2.0 * k / (np.pi * phi) * (np.arcsin(r) + r * np.sqrt(1.0 - r ** 2)))


def super_twisting_df_gain(a, omega, k1, k2):
    """Describing function of the super-twisting law ``k1 |x|^(1/2) sgn(x) + k2 int sgn(x) dt`` (complex).

    Parameters
    ----------
    a : array_like
        Amplitude of sigma [units of sigma]; > 0.
    omega : array_like
        Frequency [rad/s]; > 0.
    k1, k2 : float
        The gains of ``u = -k1 |sigma|^(1/2) sgn(sigma) + v``, ``v' = -k2 sgn(sigma)``
        [units of u per unit of sigma^(1/2)], [units of u / s].

    Returns
    -------
    numpy.ndarray
        ``N(a, omega) = SQRT_DF k1 a^(-1/2) - j 4 k2 / (pi a omega)`` (complex).

    Notes
    -----
    The first term's first Fourier coefficient: ``(4 / (pi a)) int_0^(pi/2) (a sin t)^(1/2) sin t dt`` gives
    ``SQRT_DF = 2 Gamma(5/4) / (sqrt(pi) Gamma(7/4)) = 1.1128``; the second is the relay's ``4 k2 / (pi a)``
    through an integrator, ``1 / (j omega)``.

    References
    ----------
    Boiko & Fridman (2005), "Analysis of chattering in continuous sliding-mode controllers", IEEE TAC 50(9);
    Boiko, Fridman, Pisano & Usai (2007), "Analysis of chattering in systems with second-order sliding modes",
    IEEE TAC 52(11).

    Examples
    --------
    >>> from robustctl.analysis.limit_cycle import super_twisting_df_gain, SQRT_DF
    >>> n = complex(super_twisting_df_gain(4.0, 10.0, 3.0, 5.0))
    >>> round(n.real / (SQRT_DF * 1.5), 12), round(n.imag * np.pi * 40 / 20, 12)
    (1.0, -1.0)
    """
    a, omega = np.asarray(a, float), np.asarray(omega, float)
    return SQRT_DF * k1 / np.sqrt(a) - 1j * 4.0 * k2 / (np.pi * a * omega)


def _loop(loop):
    if not isinstance(loop, Loop):
        fail("loop", type(loop).__name__, "is not a Loop", "build one: Loop(plant, actuator, delay)")
    return loop


def relay_df(loop: Loop, k: float, *, omega_range=None) -> LimitCycle:
    """The describing-function prediction of the cycle under ``u = -k sgn(sigma)``.

    Parameters
    ----------
    loop : Loop
        The linear part from u to sigma.
    k : float
        Relay amplitude [units of u]; > 0.
    omega_range : tuple of float, optional
        Frequencies searched [rad/s].

    Returns
    -------
    LimitCycle
        At the phase crossover ``omega`` of W, amplitude ``a = 4 k abs(W(j omega)) / pi``; no cycle
        (``exists`` false) where W's phase stays above -180 deg.

    Notes
    -----
    Harmonic balance ``W(j omega) = -1 / N(a)``, ``N(a) = 4 k / (pi a)`` (:func:`relay_df_gain`).

    References
    ----------
    Gelb & Vander Velde (1968), Chapters 2 and 4.

    Examples
    --------
    >>> from robustctl.analysis.limit_cycle import Loop, relay_df
    >>> c = relay_df(Loop(([1.0], [1.0, 0.0]), delay=0.01), k=2.0)    # integrator + delay: w = pi / (2 delay)
    >>> round(c.frequency, 6), round(c.amplitude / (8 * 2.0 * 0.01 / np.pi ** 2), 6)
    (157.079633, 1.0)
    """
    loop, k = _loop(loop), positive("k", k)
    w = loop.phase_crossover(omega_range)
    if not np.isfinite(w):
        return _none("relay", "DF")
    return _symmetric("relay", "DF", 4.0 * k * abs(loop.response(w)) / np.pi, w)


def saturation_df(loop: Loop, k: float, phi: float, *, omega_range=None) -> LimitCycle:
    """The describing-function prediction of the cycle under the boundary-layer law ``u = -k sat(sigma / phi)``.

    Parameters
    ----------
    loop : Loop
        The linear part from u to sigma.
    k : float
        Saturation level [units of u]; > 0.
    phi : float
        Boundary-layer width [units of sigma]; > 0.
    omega_range : tuple of float, optional
        Frequencies searched [rad/s].

    Returns
    -------
    LimitCycle
        A cycle at W's phase crossover ``omega`` with ``N(a) = 1 / abs(W(j omega))`` where the linear loop of
        gain ``k / phi`` is unstable there (``k abs(W) / phi > 1``); else none: sigma settles in the layer.

    Notes
    -----
    ``N(a)`` of :func:`saturation_df_gain` falls from ``k / phi`` (``a <= phi``) to 0, so ``-1 / N`` covers
    the negative real axis left of ``-phi / k`` once.

    References
    ----------
    Gelb & Vander Velde (1968), Chapter 2; Slotine & Sastry (1983) for the boundary layer.

    Examples
    --------
    >>> from robustctl.analysis.limit_cycle import Loop, saturation_df
    >>> W = Loop(([1.0], [1.0, 0.0]), delay=0.01)
    >>> saturation_df(W, k=2.0, phi=0.1).exists, saturation_df(W, k=2.0, phi=0.01).exists  # gain k/phi vs 1/|W|
    (False, True)
    """
    from scipy.optimize import brentq
    loop, k, phi = _loop(loop), positive("k", k), positive("phi", phi)
    w = loop.phase_crossover(omega_range)
    if not np.isfinite(w):
        return _none("saturation", "DF")
    need = 1.0 / abs(loop.response(w))
    if need >= k / phi:
        return _none("saturation", "DF", w)
    hi = phi
    while saturation_df_gain(hi, k, phi) > need:
        hi *= 2.0
    a = brentq(lambda a: float(saturation_df_gain(a, k, phi)) - need, phi, hi, xtol=1e-15 * hi, rtol=1e-13)
    return _symmetric("saturation", "DF", a, w)


def super_twisting_df(loop: Loop, k1: float, k2: float, *, omega_range=None) -> LimitCycle:
    """The describing-function prediction of the cycle under super-twisting.

    Parameters
    ----------
    loop : Loop
        The linear part from u to sigma.
    k1, k2 : float
        Gains of ``u = -k1 |sigma|^(1/2) sgn(sigma) + v``, ``v' = -k2 sgn(sigma)``; > 0
        [units of u per unit of sigma^(1/2)], [units of u / s].
    omega_range : tuple of float, optional
        Frequencies searched [rad/s].

    Returns
    -------
    LimitCycle
        The lowest-frequency solution of ``W(j omega) N(a, omega) = -1``; none where there is no solution
        (W's phase never enters (-180, -90) deg where the magnitudes balance).

    Notes
    -----
    With ``N`` of :func:`super_twisting_df_gain`, the phase condition ``arg N = -pi - arg W`` gives
    ``sqrt(a) = 4 k2 / (pi omega SQRT_DF k1 tan(pi + arg W))`` for each omega; the magnitude condition
    ``abs(W N) = 1`` then fixes omega. Behind ``1 / (tau s + 1)`` on ``b / s`` without delay the first gives
    ``a = (4 k2 tau / (pi SQRT_DF k1))^2``: the amplitude grows as tau^2.

    References
    ----------
    Boiko & Fridman (2005), IEEE TAC 50(9); Boiko, Fridman, Pisano & Usai (2007), IEEE TAC 52(11).

    Examples
    --------
    >>> from robustctl.analysis.limit_cycle import Loop, first_order_actuator, super_twisting_df, SQRT_DF
    >>> c = super_twisting_df(Loop(([1.0], [1.0, 0.0]), first_order_actuator(0.01)), k1=3.0, k2=4.0)
    >>> round(c.amplitude / (4 * 4.0 * 0.01 / (np.pi * SQRT_DF * 3.0)) ** 2, 9)
    1.0
    """
    loop, k1, k2 = _loop(loop), positive("k1", k1), positive("k2", k2)
    grid = loop._grid(omega_range)
    phase = np.unwrap(np.angle(loop.response(grid)))

    def sqrt_a(w):
        ph = np.interp(w, grid, phase) if np.ndim(w) else float(np.interp(w, grid, phase))
        exact = np.angle(loop.response(w))
        ph = exact + 2 * np.pi * np.round((ph - exact) / (2 * np.pi))        # exact, on the unwrapped branch
        with np.errstate(divide="ignore", invalid="ignore"):
            return 4.0 * k2 / (np.pi * w * SQRT_DF * k1 * np.tan(np.pi + ph)), ph

    def resid(w):
        x, ph = sqrt_a(w)
        ok = (ph > -np.pi) & (ph < -np.pi / 2)
        n = np.abs(super_twisting_df_gain(np.where(ok, x, 1.0) ** 2, w, k1, k2))
        return np.where(ok, np.log(np.abs(loop.response(w)) * n), np.nan)

    w = _first_root(resid, grid, keep=lambda w: np.isfinite(resid(w)))
    if not np.isfinite(w):
        return _none("super-twisting", "DF", math.nan)
    return _symmetric("super-twisting", "DF", float(sqrt_a(w)[0]) ** 2, w)


def lprs(loop: Loop, omega, *, n_terms: int = 20000) -> np.ndarray:
    """Boiko's locus of a perturbed relay system J(omega) of ``loop``.

    Parameters
    ----------
    loop : Loop
        The linear part W (the delay included).
    omega : array_like
        Frequencies [rad/s]; > 0.
    n_terms : int
        Terms of each series; the alternating real series is summed to ``n_terms`` and averaged over its last
        two partial sums.

    Returns
    -------
    numpy.ndarray
        J(omega), complex (shape of ``omega``).

    Notes
    -----
    ::

        J(w) = sum_{k>=1} (-1)^(k+1) Re W(j k w) + j sum_{k>=1} Im W(j (2k-1) w) / (2k-1)

    ``(4 c / pi) Im J(w)`` is sigma at the switching instant of a symmetric relay cycle of amplitude c and
    frequency w; the relay without hysteresis oscillates where ``Im J = 0`` (:func:`relay_lprs`), and
    ``-1 / (2 Re J)`` is the relay's equivalent gain for slow inputs. For ``K / (s (T s + 1))``, with
    ``alpha = pi / (w T)``: ``J = -K T (1 - alpha / sinh(alpha)) / 2 - j (pi^2 K / (8 w)) (1 - (2 / alpha) tanh(alpha / 2))``.

    References
    ----------
    Boiko (2009), *Discontinuous Control Systems: Frequency-Domain Analysis and Design*, Birkhauser, Chapter 2.

    Examples
    --------
    >>> from robustctl.analysis.limit_cycle import Loop, lprs
    >>> J = complex(lprs(Loop(([1.0], [1.0, 0.0]), delay=0.01), np.pi / 0.02)[()])     # delay 0.01: w = pi / (2 delay)
    >>> abs(J.imag) < 1e-12
    True
    """
    loop = _loop(loop)
    omega = np.asarray(omega, float)
    if np.any(~(omega > 0)):
        fail("omega", omega, "must be positive", "give frequencies > 0 [rad/s]")
    k = np.arange(1, positive_int("n_terms", n_terms, minimum=2) + 1, dtype=float)
    odd = 2 * k - 1
    sign = (-1.0) ** (k + 1)
    out = np.empty(omega.size, complex)
    for i, w in enumerate(omega.reshape(-1)):             # one frequency at a time: n_terms values each
        re = np.cumsum(sign * loop.response(w * k).real)
        out[i] = 0.5 * (re[-1] + re[-2]) + 1j * np.sum(loop.response(w * odd).imag / odd)
    return out.reshape(omega.shape)


def _square_harmonics(k, gamma, n):
    """Complex Fourier coefficients U_n (n = 1..) of u = +k on [0, gamma T), -k on [gamma T, T) (zero mean part)."""
    return 2.0 * k * (1.0 - np.exp(-2j * np.pi * n * gamma)) / (2j * np.pi * n)


def _wave(loop, omega, k, gamma, theta, n_harm):
    """The zero-mean part of sigma = W u (u of :func:`_square_harmonics`) at phases ``theta`` (fractions of T)."""
    n = np.arange(1, n_harm + 1, dtype=float)
    coef = loop.response(n * omega) * _square_harmonics(k, gamma, n)
    return 2.0 * np.real(np.exp(2j * np.pi * np.multiply.outer(theta, n)) @ coef)


def relay_lprs(loop: Loop, k: float, *, bias: float = 0.0, omega_range=None, n_terms: int = 20000,
               n_harmonics: int = 1000) -> LimitCycle:
    """The exact cycle of ``u = -k sgn(sigma) + bias`` on ``loop`` (Boiko's LPRS; bias: a constant the relay must cancel).

    Parameters
    ----------
    loop : Loop
        The linear part from u to sigma; with ``bias`` it must hold one integrator (``b / s`` times a loop of
        finite DC gain), so that the relay's mean output is ``-bias``.
    k : float
        Relay amplitude [units of u]; > 0.
    bias : float
        Constant added to the relay's output [units of u] (a drift ``f`` in ``sigma' = f + b v`` is the bias
        ``f / b``); ``abs(bias) < k``.
    omega_range : tuple of float, optional
        Frequencies searched [rad/s].
    n_terms : int
        Terms of the LPRS series (bias 0).
    n_harmonics : int
        Harmonics of the waveform from which the extremes of sigma are read.

    Returns
    -------
    LimitCycle
        Frequency and the extremes of sigma over the cycle; none (``exists`` false) where ``Im J`` has no root
        in ``omega_range`` (the relay slides: its frequency grows without bound).

    Notes
    -----
    bias 0: ``Im J(omega) = 0`` (:func:`lprs`). With a bias the relay is ``+k`` (sigma < 0) for a fraction
    ``gamma = (k - bias) / (2 k)`` of the period (zero mean through the integrator), and omega solves
    ``s(gamma T) = s(0)`` for the zero-mean part s of ``sigma = W u`` (both switching instants at sigma = 0).
    sigma itself is the Fourier series ``sum_n W(j n omega) U_n e^(j n omega t)`` of the relay's square wave
    ``U_n`` shifted to vanish at the switches; its extremes are read on a grid of the period.

    References
    ----------
    Boiko (2009), *Discontinuous Control Systems: Frequency-Domain Analysis and Design*, Chapter 2 (the LPRS)
    and Chapter 3 (asymmetric cycles, external constant inputs).

    Examples
    --------
    >>> from robustctl.analysis.limit_cycle import Loop, relay_lprs
    >>> c = relay_lprs(Loop(([1.0], [1.0, 0.0]), delay=0.01), k=2.0)           # triangle wave: a = b k delay
    >>> round(c.frequency, 4), round(c.amplitude, 4)
    (157.0796, 0.02)
    """
    loop, k = _loop(loop), positive("k", k)
    bias = finite("bias", bias)
    if abs(bias) >= k:
        fail("bias", bias, f"is not below the relay's amplitude k = {k:g} in size: the relay cannot cancel it and "
             "no cycle exists (sigma drifts away)", "raise k above abs(bias)")
    if bias != 0.0 and loop.integrators != 1:
        tf = loop.transfer_function
        fail("loop", f"num {np.asarray(tf.num[0][0]).tolist()}, den {np.asarray(tf.den[0][0]).tolist()}",
             f"has {loop.integrators} integrators", "give a loop b / s times one of "
             "finite DC gain for a biased relay (the sliding variable's loop), or bias 0")
    n_harmonics = positive_int("n_harmonics", n_harmonics, minimum=8)
    gamma = (k - bias) / (2.0 * k)
    w_df = loop.phase_crossover(omega_range) if omega_range is None else math.inf
    grid = np.geomspace(w_df / 20, w_df * 20, 300) if np.isfinite(w_df) else loop._grid(omega_range, n=300)
    if bias == 0.0:
        w = _first_root(lambda w: lprs(loop, w, n_terms=n_terms).imag, grid)
    else:
        w = _first_root(lambda w: np.array([_wave(loop, wi, k, gamma, np.array([gamma]), n_harmonics)[0]
                                            - _wave(loop, wi, k, gamma, np.array([0.0]), n_harmonics)[0]
                                            for wi in np.atleast_1d(w)]), grid)
    if not np.isfinite(w):
        return _none("relay", "LPRS")
    theta = np.linspace(0.0, 1.0, 2 * n_harmonics, endpoint=False)
    s = _wave(loop, w, k, gamma, theta, n_harmonics)
    s = s - s[0]                                          # sigma = 0 at the switch (phase 0)
    hi, lo = float(s.max()), float(s.min())
    return LimitCycle("relay", "LPRS", True, 0.5 * (hi - lo), float(w), hi, lo)


def measure_cycle(t, sigma, *, t_start: float = -np.inf, center: float = 0.0) -> LimitCycle:
    """The cycle of a simulated sigma over ``t >= t_start``, cycle by cycle: its extremes and its frequency.

    Parameters
    ----------
    t : array_like
        Sample times (T,) [s].
    sigma : array_like
        The switching variable (T,) [units of sigma].
    t_start : float
        Start of the window (after the transient) [s].
    center : float
        The level whose upward crossings delimit the cycles: the switching point (default 0) [units of sigma].

    Returns
    -------
    LimitCycle
        ``method = "measured"``: ``sigma_max`` / ``sigma_min`` the medians of each cycle's largest and smallest
        sigma, ``amplitude`` the median of each cycle's half peak-to-peak (a slow drift of the cycle's centre,
        as the reaching motion decays, does not count), frequency ``2 pi`` over the mean period between upward
        crossings of ``center``; ``exists`` false where fewer than two cycles are seen.

    Examples
    --------
    >>> from robustctl.analysis.limit_cycle import measure_cycle
    >>> t = np.linspace(0.0, 1.0, 100001)
    >>> c = measure_cycle(t, 0.05 + 0.2 * np.sin(2 * np.pi * 7 * t))
    >>> round(c.amplitude, 6), round(c.sigma_max, 6), round(c.frequency / (2 * np.pi), 4)
    (0.2, 0.25, 7.0)
    """
    t, s = np.asarray(t, float), np.asarray(sigma, float)
    if t.shape != s.shape or t.ndim != 1:
        fail("sigma", s.shape, f"does not match t {t.shape}", "give one series, sigma[i] at t[i]")
    keep = t >= t_start
    t, s = t[keep], s[keep] - finite("center", center)
    if t.size < 3:
        fail("t_start", t_start, "leaves fewer than 3 samples", "start the window earlier or run longer")
    up = np.flatnonzero((s[:-1] < 0.0) & (s[1:] >= 0.0))
    if up.size < 3:
        return LimitCycle("?", "measured", False, 0.5 * float(s.max() - s.min()), math.nan, float(s.max()),
                          float(s.min()))
    tc = t[up] - s[up] / (s[up + 1] - s[up]) * (t[up + 1] - t[up])
    w = 2.0 * math.pi * (up.size - 1) / (tc[-1] - tc[0])
    hi = np.array([s[i:j + 1].max() for i, j in zip(up[:-1], up[1:])])
    lo = np.array([s[i:j + 1].min() for i, j in zip(up[:-1], up[1:])])
    return LimitCycle("?", "measured", True, float(np.median(0.5 * (hi - lo))), float(w), float(np.median(hi)),
                      float(np.median(lo)))
