"""The regressor and the base parameters of a chain: tau = Y(q, qd, qdd, g) pi = Y_b beta, exactly.

Standard parameters (SYMORO's, and Pinocchio's regressor's): per link i, in frame i about the frame origin,
m_i, MX_i, MY_i, MZ_i (first moments, m c) and XX_i, XY_i, XZ_i, YY_i, YZ_i, ZZ_i (the inertia tensor about
the origin). A chain keeps those its model makes non-zero; their *definitions* in the spec's parameters are
the linkage's body quantities (``Body.mass``, ``Body.moment``, ``Body.inertia``), e.g. ZZ_2 = Izz2 +
Lcog2^2 m_2.

Y: the linkage is derived again (engine.dynamics.derive_raw) with each body carrying the standard-parameter
symbols instead. M, G, C and B come out linear in pi, with coefficients exact trigonometric polynomials in
the angles and the *kinematic* symbols (the lengths and offsets that place the frames, L_i, d_i). Column p of
Y collects the coefficient of pi_p in

    tau = M qdd + B [qd_j qd_k] + C [qd^2] + G_x g_x + G_y g_y + G_z g_z,

in the symbols thetadd_i, thetad_i, g_x, g_y, g_z (the names of the JSON's "accelerations", "rates" and
"gravity").

Base parameters: the columns of Y are taken in a fixed order of preference - link by link from the base,
within a link XX, XY, XZ, YZ, ZZ, MX, MY before YY, MZ, m (the parameters Khalil's rules regroup into an
earlier link go last) - and a column is kept when it is independent of the kept ones over the field of
rational functions of the kinematic symbols. Independence and every dependency are decided by exact sparse
elimination over QQ[kinematic symbols] (pivots on constant entries where there are any, fraction-free
otherwise), so nothing rests on sampling. Each dependent column is an exact combination
col_d = sum_k c_dk col_k of kept ones, hence

    Y pi = sum_k col_k (pi_k + sum_d c_dk pi_d) = Y_b beta,   beta_k = pi_k + sum_d c_dk pi_d.

Naming: a base parameter is named after the standard parameter whose column it keeps, with an ``R`` suffix
when other parameters are regrouped into it (ZZ_1R = ZZ_1 + L_1^2 m_2 + ...), and keeps the plain name when
nothing is (ZZ_3). Parameters whose column is zero (m_1, XX_1, ... of a link turning about a fixed axis)
do not enter tau at all and are in no base parameter.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from fractions import Fraction
from functools import cached_property, lru_cache
from itertools import combinations
from types import MappingProxyType

import sympy as sp

from chaindyn_cli.engine.compact import Compactor, LinearCompactor
from chaindyn_cli.engine.derivation import Derivation
from chaindyn_cli.engine.derivation import _mass_matrix_with_constants as group_mass_matrix
from chaindyn_cli.engine.dynamics import RawDynamics, derive_raw
from chaindyn_cli.engine.trigpoly import TrigPoly
from chaindyn_cli.model import symbols
from chaindyn_cli.model.linkage import Body, Linkage, linkage_from_spec
from chaindyn_cli.model.spec import ChainSpec

#: A polynomial in the kinematic symbols: exponent vector -> rational coefficient.
Poly = dict[tuple[int, ...], Fraction]
#: Where an entry of Y sits: (row i, signal index, trig kind, frequency vector).
Key = tuple[int, int, int, tuple[int, ...]]
#: A column of Y, exactly: key -> polynomial in the kinematic symbols.
Column = dict[Key, Poly]

#: Within a link, the order in which columns are preferred as base parameters (kept first); a joint's rotor
#: inertia Ia (with armature) last, so that where it cannot be told from ZZ (a joint on the base) it regroups
#: into ZZ_iR.
PREFERENCE: tuple[str, ...] = ("XX", "XY", "XZ", "YZ", "ZZ", "MX", "MY", "YY", "MZ", "m", "Ia")
GRAVITY_AXES: tuple[str, ...] = ("x", "y", "z")
#: Y and Y_b are compacted like every published matrix, separation search included, while Y_b's exact columns
#: have at most this many terms (the family: up to 148; four-link chains: up to 993; a six-link chain with
#: inertia: 4800; a six-joint arm imported from URDF: 13382); past it, to the linear form only, which costs a
#: fifteenth there for 50-60 % more operations (bench/RESULTS-identification.md).
SEPARATION_BUDGET = 2000


def acceleration(i: int) -> sp.Symbol:
    return symbols.by_name(f"thetadd_{i}")


def rate(i: int) -> sp.Symbol:
    return symbols.by_name(f"thetad_{i}")


def gravity(axis: str) -> sp.Symbol:
    """g_x, g_y, g_z: the upward acceleration of the base (docs/conventions.md)."""
    return symbols.by_name(f"g_{axis}")


@dataclass(frozen=True)
class Signal:
    """What multiplies a matrix entry in tau: thetadd_k, thetad_j thetad_k, thetad_j^2 or g_w.

    kind is "acceleration", "product", "square" or "gravity"; joints are 0-based (k; j, k; j), axis is
    x, y or z for gravity."""

    kind: str
    joints: tuple[int, ...] = ()
    axis: str = ""

    def symbol(self) -> sp.Expr:
        if self.kind == "acceleration":
            return acceleration(self.joints[0] + 1)
        if self.kind == "product":
            return rate(self.joints[0] + 1) * rate(self.joints[1] + 1)
        if self.kind == "square":
            return rate(self.joints[0] + 1) ** 2
        return gravity(self.axis)


def signals(n: int) -> tuple[Signal, ...]:
    """The order of the signals in tau: accelerations, rate products (B's columns), squares, gravity."""
    return (
        *(Signal("acceleration", (k,)) for k in range(n)),
        *(Signal("product", jk) for jk in combinations(range(n), 2)),
        *(Signal("square", (j,)) for j in range(n)),
        *(Signal("gravity", axis=w) for w in GRAVITY_AXES),
    )


def _entry(raw: RawDynamics, i: int, signal: Signal, pairs: list[tuple[int, int]]) -> TrigPoly:
    """The matrix entry of row i that `signal` multiplies."""
    if signal.kind == "acceleration":
        return raw.M[i][signal.joints[0]]
    if signal.kind == "product":
        return raw.B[i][pairs.index(signal.joints)]  # type: ignore[arg-type]
    if signal.kind == "square":
        return raw.C[i][signal.joints[0]]
    return raw.G[signal.axis][i]


# ---------------------------------------------------------------------------------------------------
# Results
# ---------------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class BaseParameters:
    """beta = K pi: the identifiable combinations, and Y_b (the kept columns of Y)."""

    parameters: tuple[sp.Symbol, ...]
    columns: tuple[int, ...]  # for each beta, the index into pi of the column it keeps
    regrouping: Mapping[sp.Symbol, sp.Expr]  # beta -> expression in pi (a row of K)
    definitions: Mapping[sp.Symbol, sp.Expr]  # beta -> expression in the spec's parameters
    K: sp.ImmutableMatrix  # len(beta) x len(pi), entries in the kinematic symbols
    regressor: Regressor = field(repr=False, compare=False)
    gravity: tuple[Fraction, ...] | None = None  # the one gravity vector they hold for; None: every gravity

    @cached_property
    def Y(self) -> sp.ImmutableMatrix:
        """Y_b: n x len(beta), compact (only these columns of Y are compacted)."""
        return self.regressor.compact_columns(self.columns)

    @cached_property
    def terms(self) -> int:
        """How large Y_b is: the terms of its exact columns (a term per frequency and kinematic monomial)."""
        return sum(len(poly) for k in self.columns for poly in self.regressor.columns[k].values())

    def __len__(self) -> int:
        return len(self.parameters)

    def __reduce__(self) -> tuple[object, tuple[object, ...]]:
        """Pickled as its chain's linkage (and gravity), like Regressor."""
        return _base_of, (self.regressor.linkage, self.gravity, self.regressor.armature)


@dataclass(frozen=True, eq=False)
class Regressor:
    """tau = Y pi for one chain. `columns` is Y exactly (for proofs and fast numeric evaluation)."""

    linkage: Linkage = field(repr=False)
    name: str
    numlinks: int
    parameters: tuple[sp.Symbol, ...]  # pi
    definitions: Mapping[sp.Symbol, sp.Expr]  # pi -> expression in the spec's parameters
    kinematic: tuple[sp.Symbol, ...]  # the parameters Y itself contains
    columns: tuple[Column, ...] = field(repr=False)
    armature: bool = False  # pi holds every joint's rotor inertia Ia_i (its column: thetadd_i in row i)

    def __reduce__(self) -> tuple[object, tuple[object, ...]]:
        """Pickled as its linkage (the mappings are read-only proxies); rebuilt in milliseconds."""
        return regressor, (self.linkage, self.armature)

    @cached_property
    def base(self) -> BaseParameters:
        """The base parameters (computed on first use, in milliseconds)."""
        return _base_parameters(self)

    def floor(self, axis: str) -> BaseParameters:
        """The base parameters of the robot standing on the floor: gravity fixed along the base's `axis`
        (x, y or z; any magnitude and sign give the same ones). See base_for_gravity."""
        found = self._floors.get(axis)
        if found is None:
            found = self._floors[axis] = base_for_gravity(self, floor_gravity(axis))
        return found

    @cached_property
    def _floors(self) -> dict[str, BaseParameters]:
        return {}

    @property
    def angles(self) -> tuple[sp.Symbol, ...]:
        return tuple(symbols.theta(i) for i in range(1, self.numlinks + 1))

    @property
    def rates(self) -> tuple[sp.Symbol, ...]:
        return tuple(rate(i) for i in range(1, self.numlinks + 1))

    @property
    def accelerations(self) -> tuple[sp.Symbol, ...]:
        return tuple(acceleration(i) for i in range(1, self.numlinks + 1))

    @property
    def gravity(self) -> tuple[sp.Symbol, ...]:
        return tuple(gravity(w) for w in GRAVITY_AXES)

    @property
    def signals(self) -> tuple[Signal, ...]:
        return signals(self.numlinks)

    @cached_property
    def kinematic_in_y(self) -> frozenset[sp.Symbol]:
        """The kinematic symbols some entry of Y contains (d_1, a shift along the base's z axis, is in none)."""
        used = {
            k for column in self.columns for poly in column.values() for mono in poly for k, e in enumerate(mono) if e
        }
        return frozenset(symbol for k, symbol in enumerate(self.kinematic) if k in used)

    @cached_property
    def torque_parameters(self) -> tuple[sp.Symbol, ...]:
        """The linkage's parameters some torque depends on, in its order: the lengths in Y and the symbols of the
        base parameters' definitions (any gravity). A tip link's length, or Ixx1 of a first joint about z, is not
        one of them."""
        used = set(self.kinematic_in_y).union(*(d.free_symbols for d in self.base.definitions.values()))
        return tuple(sym for sym in self.linkage.parameters if sym in used)

    @property
    def unused(self) -> tuple[sp.Symbol, ...]:
        """Standard parameters that do not enter tau at all (zero columns)."""
        return tuple(p for p, column in zip(self.parameters, self.columns) if not column)

    @cached_property
    def Y(self) -> sp.ImmutableMatrix:
        """n x len(pi), each entry the sum over signals of signal * compact coefficient."""
        return self.compact_columns(range(len(self.parameters)))

    @cached_property
    def _compactor(self) -> Compactor:
        """The derivation's compaction while Y_b is at most SEPARATION_BUDGET terms, else the linear form."""
        if self.base.terms <= SEPARATION_BUDGET:
            return Compactor(self.kinematic, self.angles)
        return LinearCompactor(self.kinematic, self.angles)

    @cached_property
    def _compact(self) -> dict[int, tuple[sp.Expr, ...]]:
        return {}

    def compact_columns(self, columns: Iterable[int]) -> sp.ImmutableMatrix:
        """The given columns of Y (indices into pi), compact; each column is compacted once."""
        chosen = list(columns)
        for p in chosen:
            if p not in self._compact:
                self._compact[p] = self._compact_column(p)
        rows = [[self._compact[p][i] for p in chosen] for i in range(self.numlinks)]
        return sp.ImmutableMatrix(rows) if rows else sp.ImmutableMatrix(0, len(chosen), [])

    def _compact_column(self, p: int) -> tuple[sp.Expr, ...]:
        n, nk = self.numlinks, len(self.kinematic)
        sig = [s.symbol() for s in self.signals]
        grouped: list[dict[int, dict]] = [{} for _ in range(n)]
        for (r, s, kind, freq), poly in self.columns[p].items():
            target = grouped[r].setdefault(s, {})
            for mono, c in poly.items():
                target[(kind, freq, mono)] = c
        return tuple(
            sp.Add(*(sig[s] * self._compactor.compact_real(TrigPoly(t, n, nk)) for s, t in sorted(row.items())))
            for row in grouped
        )

    def coefficient(self, p: int, i: int, signal: int) -> TrigPoly:
        """The exact coefficient of signal `signal` in row i of column p, over the kinematic symbols."""
        terms = {
            (kind, freq, mono): c
            for (r, s, kind, freq), poly in self.columns[p].items()
            if r == i and s == signal
            for mono, c in poly.items()
        }
        return TrigPoly(terms, self.numlinks, len(self.kinematic))


# ---------------------------------------------------------------------------------------------------
# Construction
# ---------------------------------------------------------------------------------------------------


def standard_parameters(
    linkage: Linkage, armature: bool = False
) -> tuple[tuple[sp.Symbol, ...], dict[sp.Symbol, sp.Expr]]:
    """The standard parameters the linkage makes non-zero, per link in STANDARD_NAMES order and then the
    rotor inertia Ia_i of its joint (where the linkage has one, or every joint's with `armature`), and their
    definitions (the body quantities about the frame origin; Ia_i the rotor's - its value where the spec's
    values fix it, 0 included -, or itself where the linkage models no rotor)."""
    parameters: list[sp.Symbol] = []
    definitions: dict[sp.Symbol, sp.Expr] = {}
    for body in linkage.bodies:
        for name, quantity in zip(symbols.STANDARD_NAMES, _body_quantities(body)):
            value = sp.expand(quantity)
            if value != 0:
                sym = symbols.standard(name, body.index)
                parameters.append(sym)
                definitions[sym] = value
        if body.rotor != 0 or armature:
            rotor = symbols.armature(body.index)
            parameters.append(rotor)
            # a rotor the chain models is its value, 0 included (Ia_5: 0 is fixed at 0); one it leaves out is
            # the symbol `armature` adds, to estimate
            definitions[rotor] = body.rotor if body.rotor != 0 or body.drive else rotor
    return tuple(parameters), definitions


def _body_quantities(body: Body) -> tuple[sp.Expr, ...]:
    """m, MX, MY, MZ, XX, XY, XZ, YY, YZ, ZZ of a body, in symbols.STANDARD_NAMES order."""
    return (body.mass, *body.moment, *body.inertia)


def kinematic_symbols(linkage: Linkage) -> tuple[sp.Symbol, ...]:
    """The parameters that place the frames (in the linkage's order): what Y contains besides motion."""
    used: set[sp.Symbol] = set()
    for body in linkage.bodies:
        for expr in body.translation:
            used |= sp.sympify(expr).free_symbols
    ordered = [p for p in linkage.parameters if p in used]
    return tuple(ordered + sorted(used - set(ordered), key=str))


def standard_linkage(linkage: Linkage, armature: bool = False) -> Linkage:
    """The same frames, each body carrying its standard-parameter symbols (zero where the model has zero) and
    its rotor Ia_i (as standard_parameters); its parameters are the kinematic symbols, then pi."""
    parameters, _ = standard_parameters(linkage, armature)
    chosen = set(parameters)
    bodies = []
    for body in linkage.bodies:
        values = [
            symbols.standard(name, body.index) if symbols.standard(name, body.index) in chosen else sp.Integer(0)
            for name in symbols.STANDARD_NAMES
        ]
        rotor = symbols.armature(body.index)
        bodies.append(
            replace(
                body,
                mass=values[0],
                moment=tuple(values[1:4]),
                inertia=tuple(values[4:]),
                rotor=rotor if rotor in chosen else sp.Integer(0),
            )
        )
    kinematic = kinematic_symbols(linkage)
    assert not set(kinematic) & chosen, "kinematic symbols and standard parameters overlap"
    return Linkage(linkage.name, tuple(bodies), kinematic + parameters)


def _columns(raw: RawDynamics, nkin: int, nparams: int, n: int) -> tuple[Column, ...]:
    """Split every entry of tau by the standard parameter each term holds (exactly one, to the first power)."""
    columns: list[Column] = [{} for _ in range(nparams)]
    pairs = list(combinations(range(n), 2))
    for s, signal in enumerate(signals(n)):
        for i in range(n):
            for (kind, freq, mono), c in _entry(raw, i, signal, pairs).terms.items():
                held = [p for p in range(nparams) if mono[nkin + p]]
                if len(held) != 1 or mono[nkin + held[0]] != 1:
                    raise AssertionError(f"{raw.parameters}: a term of tau is not linear in the standard parameters")
                poly = columns[held[0]].setdefault((i, s, kind, freq), {})
                poly[mono[:nkin]] = poly.get(mono[:nkin], Fraction(0)) + c
    for column in columns:
        for key in [k for k, poly in column.items() if not any(poly.values())]:
            del column[key]
    return tuple(columns)


def _linkage_of(source: ChainSpec | Derivation | Linkage) -> Linkage:
    if isinstance(source, Linkage):
        return source
    if isinstance(source, Derivation):
        return linkage_from_spec(source.spec)
    return linkage_from_spec(source)


def regressor(source: ChainSpec | Derivation | Linkage, armature: bool = False) -> Regressor:
    """Y, pi and the base parameters of a chain (a spec, its derivation, or a linkage); cached. pi holds the
    rotor inertias Ia_i the spec models (`armature: 1`); with `armature`, every joint's (identification of a
    geared robot whose spec models none: tau_i gains Ia_i thetadd_i), each after its link's parameters."""
    return _regressor(_linkage_of(source), armature)


def torque_parameter_names(spec: ChainSpec) -> list[str]:
    """The names of the spec's parameters that some torque depends on (Regressor.torque_parameters), every
    parameter left a symbol (its values: ignored): what a number given for a parameter may change."""
    return [sym.name for sym in regressor(replace(spec, values=())).torque_parameters]


def _base_of(linkage: Linkage, gravity: Sequence[Fraction] | None = None, armature: bool = False) -> BaseParameters:
    reg = regressor(linkage, armature)
    return reg.base if gravity is None else base_for_gravity(reg, gravity)


@lru_cache(maxsize=256)
def _regressor(linkage: Linkage, armature: bool = False) -> Regressor:
    parameters, definitions = standard_parameters(linkage, armature)
    standard = standard_linkage(linkage, armature)
    kinematic = standard.parameters[: len(standard.parameters) - len(parameters)]
    raw = derive_raw(standard)
    columns = _columns(raw, len(kinematic), len(parameters), linkage.numlinks)
    return Regressor(
        linkage,
        linkage.name,
        linkage.numlinks,
        parameters,
        MappingProxyType(definitions),
        kinematic,
        columns,
        armature,
    )


# ---------------------------------------------------------------------------------------------------
# Base parameters: exact elimination over QQ[kinematic symbols]
# ---------------------------------------------------------------------------------------------------


def _preference(parameter: sp.Symbol) -> tuple[int, int]:
    name, _, index = parameter.name.partition("_")
    return int(index), PREFERENCE.index(name)


def _poly_mul(a: Poly, b: Poly) -> Poly:
    out: Poly = {}
    for m1, c1 in a.items():
        for m2, c2 in b.items():
            m = tuple(x + y for x, y in zip(m1, m2))
            out[m] = out.get(m, Fraction(0)) + c1 * c2
    return {m: c for m, c in out.items() if c}


def _poly_axpy(y: Poly, a: Poly, x: Poly) -> Poly:
    """y - a x."""
    out = dict(y)
    for m, c in _poly_mul(a, x).items():
        value = out.get(m, Fraction(0)) - c
        if value:
            out[m] = value
        else:
            out.pop(m, None)
    return out


def _vector_axpy(y: dict, a: Poly, x: dict) -> dict:
    """y - a x for sparse vectors of polynomials."""
    out = dict(y)
    for key, poly in x.items():
        value = _poly_axpy(out.get(key, {}), a, poly)
        if value:
            out[key] = value
        else:
            out.pop(key, None)
    return out


def _vector_scale(y: dict, a: Poly) -> dict:
    return {key: _poly_mul(a, poly) for key, poly in y.items()}


@dataclass
class _Pivot:
    key: object
    value: Poly  # the pivot entry: {zero: 1} after normalising a constant pivot
    reduced: dict  # the reduced vector
    combination: dict[int, Poly]  # reduced = sum combination[j] * original column j


def dependencies(
    vectors: Mapping[int, Mapping[object, Poly]], order: Iterable[int], nvars: int
) -> tuple[list[int], dict[int, tuple[Poly, dict[int, Poly]]]]:
    """Greedy exact elimination over QQ[x_1..x_nvars]: vectors taken in `order`, each kept when independent of
    the kept ones over QQ(x). Returns the kept indices (in order) and, for each other index d,
    (s, {k: N_k}) with s * v_d = sum_k N_k v_k (s a non-zero polynomial; 1 whenever every pivot used is a
    constant, which makes the coefficients polynomials)."""
    one = (0,) * nvars
    unit = {one: Fraction(1)}
    pivots: list[_Pivot] = []
    kept: list[int] = []
    relations: dict[int, tuple[Poly, dict[int, Poly]]] = {}
    for index in order:
        vector = {key: dict(poly) for key, poly in vectors[index].items()}
        combination: dict[int, Poly] = {index: dict(unit)}
        for pivot in pivots:
            a = vector.get(pivot.key)
            if not a:
                continue
            if pivot.value != unit:  # fraction-free: scale by the pivot first
                vector = _vector_scale(vector, pivot.value)
                combination = _vector_scale(combination, pivot.value)
            vector = _vector_axpy(vector, a, pivot.reduced)
            combination = _vector_axpy(combination, a, pivot.combination)
        if not vector:
            scale = combination.pop(index)
            relations[index] = (scale, {k: {m: -c for m, c in poly.items()} for k, poly in combination.items()})
            continue
        constant = sorted((k for k, poly in vector.items() if set(poly) == {one}), key=repr)
        if constant:
            key = constant[0]
            inverse = {one: 1 / vector[key][one]}
            vector = _vector_scale(vector, inverse)
            combination = _vector_scale(combination, inverse)
            pivots.append(_Pivot(key, dict(unit), vector, combination))
        else:
            key = min(vector, key=lambda k: (len(vector[k]), repr(k)))
            pivots.append(_Pivot(key, vector[key], vector, combination))
        kept.append(index)
    return kept, relations


def _to_expr(poly: Poly, variables: tuple[sp.Symbol, ...]) -> sp.Expr:
    return sp.Add(
        *(
            sp.Rational(c.numerator, c.denominator) * sp.Mul(*(v**e for v, e in zip(variables, mono)))
            for mono, c in sorted(poly.items())
        )
    )


def _coefficient(numerator: Poly, scale: Poly, variables: tuple[sp.Symbol, ...]) -> sp.Expr:
    """numerator / scale as an expression, a polynomial whenever the division is exact."""
    one = (0,) * len(variables)
    if set(scale) == {one}:
        return _to_expr({m: c / scale[one] for m, c in numerator.items()}, variables)
    quotient = sp.cancel(_to_expr(numerator, variables) / _to_expr(scale, variables))
    return sp.expand(quotient) if quotient.is_polynomial(*variables) else quotient


def _base_parameters(
    reg: Regressor, columns: Sequence[Column] | None = None, gravity: tuple[Fraction, ...] | None = None
) -> BaseParameters:
    pi = reg.parameters
    order = sorted(range(len(pi)), key=lambda p: _preference(pi[p]))
    vectors = dict(enumerate(reg.columns if columns is None else columns))
    kept, relations = dependencies(vectors, order, len(reg.kinematic))
    kept.sort()
    grouped: dict[int, list[tuple[int, sp.Expr]]] = {k: [] for k in kept}
    for d in sorted(relations):
        scale, numerators = relations[d]
        for k, numerator in numerators.items():
            if numerator:
                grouped[k].append((d, _coefficient(numerator, scale, reg.kinematic)))
    parameters, regrouping, definitions = [], {}, {}
    K = sp.zeros(len(kept), len(pi))
    for row, k in enumerate(kept):
        standard = pi[k]
        name = standard.name + "R" if grouped[k] else standard.name
        beta = symbols.by_name(name) if grouped[k] else standard
        K[row, k] = 1
        expression = standard
        for d, c in grouped[k]:
            K[row, d] = c
            expression += c * pi[d]
        parameters.append(beta)
        regrouping[beta] = expression
        definitions[beta] = sp.expand(expression.xreplace(dict(reg.definitions)))
    return BaseParameters(
        tuple(parameters),
        tuple(kept),
        MappingProxyType(regrouping),
        MappingProxyType(definitions),
        sp.ImmutableMatrix(K),
        reg,
        gravity,
    )


def gravity_columns(reg: Regressor, g: Sequence[Fraction]) -> tuple[Column, ...]:
    """Y's columns when gravity is one fixed vector g = (g_x, g_y, g_z): the three gravity signals become one."""
    n = reg.numlinks
    first = len(signals(n)) - len(GRAVITY_AXES)  # the gravity signals come last
    merged: list[Column] = []
    for column in reg.columns:
        out: dict = {}
        for (i, s, kind, freq), poly in column.items():
            weight = Fraction(1) if s < first else Fraction(g[s - first])
            if not weight:
                continue
            key = (i, min(s, first), kind, freq)
            into = out.setdefault(key, {})
            for mono, c in poly.items():
                into[mono] = into.get(mono, Fraction(0)) + weight * c
        merged.append({key: poly for key, poly in out.items() if any(poly.values())})
    return tuple(merged)


def base_for_gravity(reg: Regressor, g: Sequence[Fraction]) -> BaseParameters:
    """The base parameters when gravity is the same vector g in every sample (a robot standing still on the
    floor). Fewer combinations reach the torques than with gravity in every direction: a first moment that
    only horizontal gravity turns drops out, and a mass on an offset from a vertical first joint is seen
    only as inertia about it, so it regroups into ZZ_1R. K holds for this g only; Y_b is the kept columns of
    Y, evaluated at g."""
    return _base_parameters(reg, gravity_columns(reg, g), tuple(Fraction(c) for c in g))


def floor_gravity(axis: str) -> tuple[Fraction, ...]:
    """A unit gravity vector along the base's x, y or z axis."""
    return tuple(Fraction(a == axis) for a in GRAVITY_AXES)


# ---------------------------------------------------------------------------------------------------
# For documents, JSON and code: what the published results need
# ---------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ConstantRelation:
    """How a grouped constant a_k of the derivation relates to the base parameters."""

    constant: sp.Symbol
    definition: sp.Expr
    equals: tuple[tuple[sp.Symbol, sp.Rational], ...]  # (beta, r) with a_k = r * beta, by definition
    expression: sp.Expr | None  # a_k as a combination of betas (coefficients in the lengths), if it is one

    @property
    def is_base_parameter(self) -> bool:
        return bool(self.equals)


@dataclass(frozen=True)
class FloorRelation:
    """How the base parameters of the robot on the floor (gravity along one base axis) stand to the general
    ones: those whose column of Y_b vanishes there, and each floor one as a general one with others
    regrouped into it (beta_floor = K_floor pi is such a combination of the rows of K, since the floor's
    kept columns are among the general ones, with the same order of preference)."""

    axis: str
    count: int  # how many base parameters the floor has
    dropped: tuple[sp.Symbol, ...]  # general betas that no longer enter tau
    regrouped: tuple[tuple[sp.Symbol, sp.Symbol, tuple[tuple[sp.Expr, sp.Symbol], ...]], ...]
    # (floor beta, the general beta whose column it keeps, ((coefficient, general beta regrouped into it), ...))


def floor_relation(reg: Regressor, axis: str) -> FloorRelation:
    """The floor's base parameters (Regressor.floor) in terms of the general ones."""
    general, floor = reg.base, reg.floor(axis)
    where = {column: row for row, column in enumerate(general.columns)}
    used: set[sp.Symbol] = set()
    regrouped = []
    for row, column in enumerate(floor.columns):
        kept = general.parameters[where[column]]
        others = tuple(
            (sp.factor(floor.K[row, c]), general.parameters[i])
            for i, c in enumerate(general.columns)
            if c != column and floor.K[row, c] != 0
        )
        used.update([kept, *(beta for _, beta in others)])
        if others:
            regrouped.append((floor.parameters[row], kept, others))
    dropped = tuple(beta for beta in general.parameters if beta not in used)
    return FloorRelation(axis, len(floor), dropped, tuple(regrouped))


@dataclass(frozen=True)
class Identification:
    """What a derived chain's documents, JSON and code show of its identification: the regressor with Y and
    Y_b compact, how the grouped constants a_k relate to the base parameters, and what changes on the floor."""

    regressor: Regressor
    relations: tuple[ConstantRelation, ...]
    floor: FloorRelation


def derive_identification(derivation: Derivation) -> Identification:
    """The regressor's part of a derivation, computed in full (Y compacted column by column, Y_b among them,
    the constants' relations): the symbolic work that follows derive(), done once, so that rendering only
    prints and lays out. The pipeline runs it as a stage of its own ("regressor") and hands it to rendering."""
    reg = regressor(derivation)
    reg.Y  # noqa: B018 - every column compact, once (the JSON's Y; Y_b's columns are among them)
    reg.base.Y  # noqa: B018
    return Identification(reg, constant_relations(derivation), floor_relation(reg, derivation.spec.floor_axis))


def constant_relations(derivation: Derivation) -> tuple[ConstantRelation, ...]:
    """For every a_k: the base parameters it equals (a rational multiple of the definition), and its
    expression as a combination of base parameters with coefficients in the kinematic symbols (betas taken
    in Khalil's order of preference, so a point mass's ZZ before its equal YY), or None."""
    reg = regressor(derivation)
    base = reg.base
    kinematic = reg.kinematic
    ordered = sorted(range(len(base)), key=lambda b: _preference(reg.parameters[base.columns[b]]))
    definitions = [base.definitions[beta] for beta in base.parameters]
    others = sorted(
        set().union(*(e.free_symbols for e in (*definitions, *(d for _, d in derivation.constants)))) - set(kinematic),
        key=str,
    )
    # every polynomial once, as exponent dictionaries over (others, kinematic): cheap exact comparisons. A
    # definition may be rational in the kinematic symbols (K's entries are: an offset chain regroups with
    # 1/(L_1 + d_2)); its numerator stands for it, the denominator (kinematic symbols only) goes with the
    # coefficient.
    variables = (*others, *kinematic)
    fractions = [sp.fraction(sp.together(definition)) for definition in definitions]
    beta_terms = [_as_dict(sp.expand(numerator), variables) for numerator, _ in fractions]
    denominators = [denominator for _, denominator in fractions]
    vectors: dict[int, dict[tuple[int, ...], Poly]] = {b: _split_vector(beta_terms[b], len(others)) for b in ordered}
    relations = []
    for constant, definition in derivation.constants:
        terms = _as_dict(definition, variables)
        equals = []
        for b in ordered:
            scaled = terms if denominators[b] == 1 else _as_dict(sp.expand(definition * denominators[b]), variables)
            ratio = _ratio(scaled, beta_terms[b])
            if ratio is not None:
                equals.append((base.parameters[b], ratio))
        _, found = dependencies({**vectors, -1: _split_vector(terms, len(others))}, [*ordered, -1], len(kinematic))
        expression = None
        if -1 in found:
            scale, numerators = found[-1]
            expression = sp.Add(
                *(
                    _times(_coefficient(numerator, scale, kinematic), denominators[b]) * base.parameters[b]
                    for b, numerator in sorted(numerators.items(), key=lambda item: ordered.index(item[0]))
                    if numerator
                )
            )
        relations.append(ConstantRelation(constant, definition, tuple(equals), expression))
    return tuple(relations)


def _times(coefficient: sp.Expr, denominator: sp.Expr) -> sp.Expr:
    """coefficient * denominator, cancelled where the denominator is not 1."""
    return coefficient if denominator == 1 else sp.factor(sp.cancel(coefficient * denominator))


def _ratio(a: Poly, b: Poly) -> sp.Rational | None:
    """r with a = r b for polynomials given as exponent dictionaries, if there is one."""
    if not a or set(a) != set(b):
        return None
    first = next(iter(a))
    r = a[first] / b[first]
    if any(a[m] != r * b[m] for m in a):
        return None
    return sp.Rational(r.numerator, r.denominator)


def _split_vector(terms: Poly, nothers: int) -> dict[tuple[int, ...], Poly]:
    """A polynomial over (others, kinematic) as a vector over monomials of `others`, entries polynomials in
    the kinematic symbols."""
    vector: dict[tuple[int, ...], Poly] = {}
    for mono, c in terms.items():
        vector.setdefault(mono[:nothers], {})[mono[nothers:]] = c
    return vector


def mass_matrix_in_base(
    reg: Regressor,
) -> tuple[tuple[tuple[sp.Symbol, sp.Expr], ...], sp.ImmutableMatrix]:
    """M written with the base parameters (the coefficients of the accelerations in Y_b), grouped by the
    derivation's own rule for constants (engine/derivation.py), so a_k become sums of base parameters
    (a_1 = ZZ_2R + ZZ_3) and products such as L_1 MX_3. Returns (constants, M); the constants' names a_k
    are the derivation's numbering of this matrix, not of the published one."""
    base, n = reg.base, reg.numlinks
    variables = (*reg.kinematic, *base.parameters)
    rows = []
    for i in range(n):
        row = []
        for k in range(n):
            terms: dict = {}
            for b, p in enumerate(base.columns):
                onehot = tuple(1 if v == b else 0 for v in range(len(base)))
                for (r, s, kind, freq), poly in reg.columns[p].items():
                    if r == i and s == k:  # signals 0..n-1 are the accelerations
                        for mono, c in poly.items():
                            terms[(kind, freq, mono + onehot)] = c
            row.append(TrigPoly(terms, n, len(variables)))
        rows.append(tuple(row))
    raw = RawDynamics(variables, tuple(rows), {}, (), ())
    return group_mass_matrix(raw, Compactor(variables, reg.angles))


# ---------------------------------------------------------------------------------------------------
# Exact proofs
# ---------------------------------------------------------------------------------------------------


def regressor_residuals(reg: Regressor) -> list[str]:
    """Y pi - tau with pi replaced by its definitions, against the chain's own derivation, in exact TrigPoly
    arithmetic: one line per signal and row where they differ (none: proven)."""
    linkage = reg.linkage
    raw = derive_raw(linkage)
    chain_parameters = linkage.parameters
    n, size = reg.numlinks, len(chain_parameters)
    position = [chain_parameters.index(k) for k in reg.kinematic]
    definitions = [_quantity(reg.definitions[p], chain_parameters, n) for p in reg.parameters]
    pairs = list(combinations(range(n), 2))
    problems = []
    for s, signal in enumerate(signals(n)):
        for i in range(n):
            total = TrigPoly.zero(n, size)
            for p, column in enumerate(reg.columns):
                terms = {}
                for (r, sig, kind, freq), poly in column.items():
                    if r == i and sig == s:
                        for mono, c in poly.items():
                            full = [0] * size
                            for at, e in zip(position, mono):
                                full[at] += e
                            terms[(kind, freq, tuple(full))] = c
                if terms:
                    total = total + TrigPoly(terms, n, size) * definitions[p]
            difference = total - _entry(raw, i, signal, pairs)
            if not difference.is_zero():
                problems.append(f"{reg.name}: row {i + 1}, {signal.symbol()}: {len(difference.terms)} terms differ")
    return problems


def _quantity(expr: sp.Expr, parameters: tuple[sp.Symbol, ...], nangles: int) -> TrigPoly:
    """An angle-free polynomial as a TrigPoly over `parameters`."""
    poly = sp.Poly(expr, *parameters, domain="QQ")
    zero = (0,) * nangles
    terms = {(0, zero, tuple(m)): Fraction(int(c.p), int(c.q)) for m, c in poly.terms()}
    return TrigPoly(terms, nangles, len(parameters))


def base_residuals(reg: Regressor) -> list[str]:
    """Y_b beta - Y pi with beta = K pi, exactly (as polynomials in the kinematic symbols and pi, entry by
    entry of every coefficient of Y; denominators of K, if any, cleared first): one line per entry where
    they differ (none: proven)."""
    variables = (*reg.kinematic, *reg.parameters)
    base = reg.base
    fractions = [sp.fraction(sp.together(base.regrouping[b])) for b in base.parameters]
    denominator = sp.lcm([den for _, den in fractions]) if fractions else sp.Integer(1)
    scaled = [_as_dict(sp.expand(num * sp.cancel(denominator / den)), variables) for num, den in fractions]
    cleared = _as_dict(denominator, variables)
    nk, npi = len(reg.kinematic), len(reg.parameters)
    minus_one = {(0,) * len(variables): Fraction(-1)}
    lift = lambda poly: {mono + (0,) * npi: c for mono, c in poly.items()}
    unit = [{(0,) * nk + tuple(int(q == p) for q in range(npi)): Fraction(1)} for p in range(npi)]
    problems = []
    for key in sorted({key for column in reg.columns for key in column}, key=repr):
        difference: Poly = {}  # Y_b beta - D Y pi at this key, D the common denominator
        for row, k in enumerate(base.columns):
            if key in reg.columns[k]:
                difference = _poly_axpy(difference, minus_one, _poly_mul(lift(reg.columns[k][key]), scaled[row]))
        for p, column in enumerate(reg.columns):
            if key in column:
                difference = _poly_axpy(difference, cleared, _poly_mul(lift(column[key]), unit[p]))
        if difference:
            problems.append(f"{reg.name}: entry {key} of Y_b beta differs from Y pi")
    return problems


def _as_dict(expr: sp.Expr, variables: tuple[sp.Symbol, ...]) -> Poly:
    """A polynomial as exponent dictionary; with no variables (every parameter a number) a constant."""
    if not variables:
        value = sp.Rational(expr)
        return {(): Fraction(int(value.p), int(value.q))} if value else {}
    poly = sp.Poly(expr, *variables, domain="QQ")
    return {tuple(m): Fraction(int(c.p), int(c.q)) for m, c in poly.terms() if c}


__all__ = [
    "SEPARATION_BUDGET",
    "BaseParameters",
    "ConstantRelation",
    "Identification",
    "Regressor",
    "Signal",
    "acceleration",
    "base_residuals",
    "constant_relations",
    "dependencies",
    "derive_identification",
    "gravity",
    "kinematic_symbols",
    "mass_matrix_in_base",
    "rate",
    "regressor",
    "regressor_residuals",
    "signals",
    "standard_linkage",
    "standard_parameters",
]
