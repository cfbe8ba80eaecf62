"""The slot contract: every function slot a component fills, its arguments, their roles and sizes, in one table.

A component's physics or law is a set of plain Python functions in named *slots* (``deriv``,
``step``, ...). :data:`SLOTS` is the one statement of what each receives; everything that calls or
analyses a slot derives its signature from it:

* the kernels' templates (:mod:`.loop`, :mod:`.calls`) and the builder's slot names (:data:`TEMPLATE`,
  :data:`TEMPLATE_OF`), and the numba types of a slot's arguments (:func:`numba_types`);
* the size analysis (:mod:`.footprint`: :data:`SIZES`, the size symbol of each argument);
* the lane transform of the blocked kernel (:mod:`.lanes`: :func:`lane_roles`);
* the C translations, for hardware (:mod:`robustctl.codegen.c`) and for the C build of the closed loop
  (:mod:`.cloop`: :func:`c_params`, :func:`c_call`, :func:`translator_kinds`);
* the message that names a missing slot (:data:`SIGNATURES`, used by :class:`robustctl.component.Component`).

Roles: ``time`` (a float the engine passes: t, Ts), ``sample`` (a float64 vector of one sample: state,
command, measurement; its own lane in the blocked kernel), ``shared`` (a vector the same for every
sample of a period: the reference), ``record`` (the component's parameter record, read by field name).
A size symbol names the vector's length (``nx``, ``nu``, ``ny``, ``nz``, ``nr``, ``nd``).
"""
from __future__ import annotations

from dataclasses import dataclass

TIME, SAMPLE, SHARED, RECORD = "time", "sample", "shared", "record"


@dataclass(frozen=True)
class Arg:
    """One argument of a slot function: its name, role and size symbol (None for a time or a record)."""

    name: str
    role: str
    size: str | None = None


@dataclass(frozen=True)
class Slot:
    """A slot: the component kind and slot name a class defines (``deriv``), the engine's name for it in a
    closed-loop template (``plant_deriv``; None for an estimator's slots, which :func:`robustctl.observed`
    composes into a law's), and its arguments in order."""

    kind: str
    name: str
    template: str | None
    args: tuple

    @property
    def signature(self) -> str:
        return f"{self.name}({', '.join(a.name for a in self.args)})"

    @property
    def record(self) -> int:
        """Index of the record argument."""
        return next(i for i, a in enumerate(self.args) if a.role == RECORD)


def _a(spec: str) -> tuple:
    """Arguments from ``"t:time x:sample/nx ..."``."""
    out = []
    for part in spec.split():
        name, rest = part.split(":")
        role, _, size = rest.partition("/")
        out.append(Arg(name, role, size or None))
    return tuple(out)


#: every slot, in the order of the closed-loop templates' slot block
SLOTS = (
    Slot("plant", "deriv", "plant_deriv", _a("t:time x:sample/nx u:sample/nu d:sample/nd p:record dx:sample/nx")),
    Slot("plant", "output", "plant_output", _a("t:time x:sample/nx u:sample/nu p:record y:sample/ny")),
    Slot("controller", "init", "ctrl_init", _a("t:time y:sample/ny r:shared/nr c:record z:sample/nz")),
    Slot("controller", "step", "ctrl_step",
         _a("t:time Ts:time y:sample/ny r:shared/nr c:record z:sample/nz u:sample/nu znew:sample/nz")),
    Slot("reference", "ref", "ref_eval", _a("t:time p:record out:shared/nr")),
    Slot("disturbance", "dist", "dist_eval", _a("t:time x:sample/nx p:record out:sample/nd")),
    Slot("actuator", "act", "act_eval", _a("u:sample/nu p:record v:sample/nu")),
    Slot("estimator", "start", None, _a("t:time y:sample/ny c:record zeta:sample/ne")),
    Slot("estimator", "estimate", None, _a("t:time y:sample/ny c:record zeta:sample/ne yhat:sample/nyhat")),
    Slot("estimator", "correct", None, _a("t:time y:sample/ny c:record zeta:sample/ne u:sample/nu")),
    Slot("estimator", "update", None,
         _a("t:time Ts:time y:sample/ny u:sample/nu c:record zeta:sample/ne zetanew:sample/ne")),
)

#: the closed-loop slots by template name
BY_TEMPLATE = {s.template: s for s in SLOTS if s.template is not None}
#: the template slot names, in order (the slot block of :mod:`.loop` and :mod:`.calls`)
TEMPLATE = tuple(BY_TEMPLATE)
#: a component's slot name -> its template slot name
TEMPLATE_OF = {s.name: s.template for s in SLOTS if s.template is not None}
#: a slot name -> "name(arguments)" (what a component's module defines)
SIGNATURES = {s.name: s.signature for s in SLOTS}
#: per template slot: (argument, size symbol or "rec" for the record or None for a time) for :mod:`.footprint`
SIZES = {s.template: tuple((a.name, "rec" if a.role == RECORD else a.size) for a in s.args) for s in SLOTS
         if s.template is not None}
#: the component (index in simulate's (plant, controller, reference, disturbance, actuator)) of each template slot
OWNER = {"plant": 0, "controller": 1, "reference": 2, "disturbance": 3, "actuator": 4}


def lane_roles(template: str) -> tuple:
    """The lane transform's role of each argument: "plain" (time, shared), "lane" (sample), "rec"."""
    return tuple({TIME: "plain", SHARED: "plain", SAMPLE: "lane", RECORD: "rec"}[a.role]
                 for a in BY_TEMPLATE[template].args)


def numba_types(template: str, record_type) -> tuple:
    """numba argument types of a template slot, its record of numba type ``record_type``."""
    from numba import types as nt
    return tuple({TIME: nt.float64, RECORD: record_type}.get(a.role, nt.float64[::1])
                 for a in BY_TEMPLATE[template].args)


def translator_kinds(template: str, record_kind) -> tuple:
    """The C translator's parameter kinds of a template slot (:mod:`robustctl.codegen.c`)."""
    from ..codegen.c import ARRAY, REAL
    return tuple({TIME: REAL, RECORD: record_kind}.get(a.role, ARRAY) for a in BY_TEMPLATE[template].args)


def c_params(template: str, record_ctype: str) -> str:
    """The C parameter list of a template slot's entry in the C loop (vectors as ``double *``)."""
    return ", ".join(f"double {a.name}" if a.role == TIME else (f"{record_ctype} *{a.name}" if a.role == RECORD
                                                                 else f"double *{a.name}")
                     for a in BY_TEMPLATE[template].args)


def c_call(template: str) -> str:
    """The arguments the C loop's entry hands the translated function: each vector with its length macro."""
    out = []
    for a in BY_TEMPLATE[template].args:
        out.append(a.name)
        if a.role in (SAMPLE, SHARED):
            out.append(f"RC_{a.size.upper()}")
    return ", ".join(out)
