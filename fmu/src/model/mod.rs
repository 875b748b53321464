//! The model core shared by the FMI 2 and FMI 3 shims: the rigid model and the elastic-strut
//! model over the generated Lagrange code. No FMI types here: values are addressed by their
//! index in the model's signal table (which the FMUs use as value references). One library
//! serves both FMUs; the token an importer instantiates with chooses the model.

mod elastic;
mod integrator;
mod rigid;

use std::ops::Range;

use psu6_equations::PoseError;
use psu6_model::signals::{self, Access, Key, Kind, Role, Table};
use psu6_model::PlatformInertia;

pub use elastic::ElasticModel;
pub use rigid::RigidModel;
#[cfg(test)]
pub(crate) use rigid::EVERY_OUTPUT;

/// Why a signal cannot be read or written.
#[derive(Clone, Debug, PartialEq)]
pub enum AccessError {
    Unknown(u32),
    WrongType(u32),
    NotSettable(u32),
}

impl std::fmt::Display for AccessError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            AccessError::Unknown(vr) => write!(f, "unknown value reference {vr}"),
            AccessError::WrongType(vr) => write!(f, "value reference {vr} has another type"),
            AccessError::NotSettable(vr) => write!(f, "value reference {vr} cannot be set now"),
        }
    }
}

/// What the shims may set in the current state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Settable {
    /// Before initialization is done: inputs and parameters.
    InputsAndParameters,
    Inputs,
}

/// Which model an FMU runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Which {
    Rigid,
    Elastic,
}

impl Which {
    /// The GUID / instantiation token of this model's FMU for the rig this library was built for.
    pub fn token(self) -> String {
        match self {
            Which::Rigid => crate::facts::guid(psu6_equations::FINGERPRINT),
            Which::Elastic => crate::facts::elastic_guid(psu6_equations::FINGERPRINT),
        }
    }

    /// The model an FMU with `token` runs, if this library has it.
    pub fn of_token(token: &str) -> Option<Which> {
        [Which::Rigid, Which::Elastic].into_iter().find(|w| w.token() == token && w.is_built())
    }

    /// The elastic model needs strut elasticity in the geometry (its parameters' defaults).
    fn is_built(self) -> bool {
        self == Which::Rigid || psu6_equations::SPRING_DEFAULT.is_some()
    }

    pub fn table(self) -> Table {
        match self {
            Which::Rigid => signals::rigid::TABLE,
            Which::Elastic => signals::elastic::TABLE,
        }
    }
}

/// One instance's model, copied whole for FMU states.
#[derive(Clone, Copy, Debug, PartialEq)]
#[allow(clippy::large_enum_variant)] // copied whole on purpose: FMU states are values
pub enum Model {
    Rigid(RigidModel),
    Elastic(ElasticModel),
}

/// A method `fn name(&mut self, ..) -> T` built for the x86-64 baseline and with AVX
/// (`name_avx`), chosen at run time like the generated functions it calls, whose AVX builds it
/// then inlines: the same operations in the same order (no FMA), so the same bits. `body` is
/// an `#[inline(always)]` method of the same arguments that holds the work.
macro_rules! avx_dispatched_method {
    ($(#[$attribute:meta])* $visibility:vis fn $name:ident / $avx:ident => $body:ident
        (&mut self $(, $argument:ident: $type:ty)*) -> $output:ty) => {
        $(#[$attribute])*
        $visibility fn $name(&mut self $(, $argument: $type)*) -> $output {
            #[cfg(target_arch = "x86_64")]
            if psu6_equations::kernel::avx() {
                // SAFETY: the CPU has AVX.
                return unsafe { self.$avx($($argument),*) };
            }
            self.$body($($argument),*)
        }

        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx")]
        unsafe fn $avx(&mut self $(, $argument: $type)*) -> $output {
            self.$body($($argument),*)
        }
    };
}
pub(crate) use avx_dispatched_method;

/// Each method of `Model` on whichever model it holds.
macro_rules! either {
    ($self:expr, $m:ident => $body:expr) => {
        match $self {
            Model::Rigid($m) => $body,
            Model::Elastic($m) => $body,
        }
    };
}

impl Model {
    pub fn new(which: Which) -> Model {
        match which {
            Which::Rigid => Model::Rigid(RigidModel::default()),
            Which::Elastic => Model::Elastic(ElasticModel::default()),
        }
    }

    pub fn which(&self) -> Which {
        match self {
            Model::Rigid(_) => Which::Rigid,
            Model::Elastic(_) => Which::Elastic,
        }
    }

    pub fn time(&self) -> f64 {
        either!(self, m => m.time())
    }

    /// Model exchange's time; the inputs' motion is extrapolated to it until they are set again.
    pub fn set_time(&mut self, time: f64) {
        either!(self, m => m.set_time(time))
    }

    /// The start time (setup or initialization).
    pub fn start_at(&mut self, time: f64) {
        either!(self, m => m.start_at(time))
    }

    pub fn reachable(&self) -> bool {
        either!(self, m => m.reachable())
    }

    /// Whether the outputs are those of the current inputs and parameters: `update` has nothing
    /// to do.
    #[inline]
    pub fn up_to_date(&self) -> bool {
        either!(self, m => m.up_to_date())
    }

    /// Recomputes the outputs if anything changed: Err names why there are none (the Real
    /// outputs keep their last valid values); Ok(Some) is a notice (a slider left its stroke).
    pub fn update(&mut self) -> Result<Option<String>, String> {
        either!(self, m => m.update())
    }

    /// Before initialization ends: the parameters' checks.
    pub fn check_parameters(&self) -> Result<(), String> {
        either!(self, m => m.check_parameters())
    }

    /// Leaving initialization: the elastic model finds its quasi-static start.
    pub fn initialize(&mut self) -> Result<(), String> {
        match self {
            Model::Rigid(_) => Ok(()),
            Model::Elastic(m) => m.initialize(),
        }
    }

    /// A co-simulation step to `time`, the inputs held as the motion at its start.
    pub fn step_to(&mut self, time: f64) -> Result<(), String> {
        match self {
            Model::Rigid(m) => {
                m.step_to(time);
                Ok(())
            }
            Model::Elastic(m) => m.step_to(time),
        }
    }

    /// Whether reading `vr` needs the outputs up to date.
    pub fn is_output(&self, vr: u32) -> bool {
        let access = match self {
            Model::Rigid(_) => &RigidModel::ACCESS[..],
            Model::Elastic(_) => &ElasticModel::ACCESS[..],
        };
        access.get(vr as usize).is_some_and(|a| matches!(a.role, Role::Output | Role::Local))
    }

    /// Reads `refs` into `out` (the model chosen once for all of them).
    #[inline]
    pub fn get_reals(&mut self, refs: &[u32], out: &mut [f64]) -> Result<(), AccessError> {
        either!(self, m => {
            if let Some(values) = consecutive(refs).and_then(|run| m.real_run(run)) {
                for (v, value) in out.iter_mut().zip(values) {
                    *v = *value;
                }
                return Ok(());
            }
            for (&vr, v) in refs.iter().zip(out) {
                *v = m.get_real(vr)?;
            }
            Ok(())
        })
    }

    /// FMI's directional (or, with `adjoint`, adjoint) derivative of `unknowns` with respect to
    /// `knowns`. An evaluation it makes puts its stroke notice, if any, in `notice` (an out
    /// parameter, not a part of the result: the result of a call per known stays small).
    #[inline]
    pub fn derivative(
        &mut self,
        variables: (&[u32], &[u32]),
        values: (&[f64], &mut [f64]),
        adjoint: bool,
        notice: &mut Option<String>,
    ) -> Result<(), String> {
        either!(self, m => m.derivative(variables, values, adjoint, notice))
    }

    /// A current column of the rigid model's Jacobian of every output (see
    /// [`RigidModel::current_column`]); None for the elastic model, which the general path serves.
    #[inline(always)]
    pub fn current_column(&self, unknowns: &[u32], known: u32) -> Option<rigid::Column<'_>> {
        match self {
            Model::Rigid(m) => m.current_column(unknowns, known),
            Model::Elastic(_) => None,
        }
    }

    /// Writes `values` to `refs`; Err names the first that cannot be set (those before it are).
    #[inline]
    pub fn set_reals(&mut self, refs: &[u32], values: &[f64], settable: Settable) -> Result<(), (u32, AccessError)> {
        either!(self, m => m.set_reals(refs, values, settable))
    }

    pub fn get_boolean(&self, vr: u32) -> Result<bool, AccessError> {
        either!(self, m => m.get_boolean(vr))
    }

    /// Value reference of `reachable`.
    pub fn reachable_reference(&self) -> u32 {
        match self {
            Model::Rigid(_) => signals::rigid::REACHABLE as u32,
            Model::Elastic(_) => signals::elastic::REACHABLE as u32,
        }
    }

    /// The number of continuous states.
    pub fn state_count(&self) -> usize {
        match self {
            Model::Rigid(_) => 0,
            Model::Elastic(_) => ElasticModel::STATES,
        }
    }

    pub fn states(&self, x: &mut [f64]) {
        if let Model::Elastic(m) = self {
            m.states(x)
        }
    }

    pub fn set_states(&mut self, x: &[f64]) -> Result<(), String> {
        match self {
            Model::Rigid(_) => Ok(()),
            Model::Elastic(m) => m.set_states(x),
        }
    }

    /// The states' derivatives; Err if the state has none. An evaluation it makes puts its
    /// stroke notice, if any, in `notice`.
    pub fn derivatives(&mut self, dx: &mut [f64], notice: &mut Option<String>) -> Result<(), String> {
        match self {
            Model::Rigid(_) => Ok(()),
            Model::Elastic(m) => m.derivatives(dx, notice),
        }
    }

    pub fn serialized_size(&self) -> usize {
        match self {
            Model::Rigid(_) => RigidModel::SERIALIZED_SIZE,
            Model::Elastic(_) => ElasticModel::SERIALIZED_SIZE,
        }
    }

    pub fn serialize(&self) -> Vec<u8> {
        either!(self, m => m.serialize())
    }

    /// The model of serialized bytes, which must be of model `which`.
    pub fn from_bytes(which: Which, bytes: &[u8]) -> Result<Model, String> {
        match which {
            Which::Rigid => RigidModel::from_bytes(bytes).map(Model::Rigid),
            Which::Elastic => ElasticModel::from_bytes(bytes).map(Model::Elastic),
        }
    }

    /// A variable's name for messages.
    pub fn variable_name(&self, vr: u32) -> String {
        self.which().table().name(vr as usize).unwrap_or_else(|| "?".into())
    }
}

/// Real signal `vr` of a model whose signals are `access`.
fn real_signal(access: &[Access], vr: u32) -> Result<Access, AccessError> {
    match access.get(vr as usize) {
        None => Err(AccessError::Unknown(vr)),
        Some(signal) if signal.kind != Kind::Real => Err(AccessError::WrongType(vr)),
        Some(&signal) => Ok(signal),
    }
}

/// Whether Real signal `vr` may be set now: Ok(true) for an input, Ok(false) for a parameter.
fn settable(access: &[Access], vr: u32, settable: Settable) -> Result<bool, AccessError> {
    match real_signal(access, vr)?.role {
        Role::Input => Ok(true),
        Role::Parameter if settable == Settable::InputsAndParameters => Ok(false),
        Role::Parameter | Role::Time | Role::Output | Role::State | Role::Local => Err(AccessError::NotSettable(vr)),
    }
}

/// `refs` as the run of value references they are when consecutive (as importers usually list
/// a model's inputs or outputs): then one check and one copy serve them all.
#[inline]
fn consecutive(refs: &[u32]) -> Option<Range<usize>> {
    let first = *refs.first()?;
    // Without a branch per reference, in 32 bits, which vectorize. A run that would wrap
    // past u32::MAX is none.
    let run = refs.iter().zip(0u32..).fold(true, |run, (&vr, k)| run & (vr.wrapping_sub(k) == first));
    let end = u64::from(first) + refs.len() as u64;
    (run && end <= u64::from(u32::MAX) + 1).then_some(first as usize..end as usize)
}

/// Per index of `access`, how many Real signals come before it (N + 1 entries): a run of
/// references is all Real where the count grows by the run's length.
const fn reals_before<const N: usize, const M: usize>(access: &[Access; N]) -> [u16; M] {
    assert!(M == N + 1);
    let mut before = [0; M];
    let mut i = 0;
    while i < N {
        before[i + 1] = before[i] + matches!(access[i].kind, Kind::Real) as u16;
        i += 1;
    }
    before
}

/// Whether every signal of `run` is Real, by [`reals_before`]'s counts.
#[inline]
fn all_real(reals_before: &[u16], run: &Range<usize>) -> bool {
    run.end < reals_before.len() && usize::from(reals_before[run.end] - reals_before[run.start]) == run.len()
}

/// Writes `new` to `refs` of a model whose signals are `access`. Setting an input makes `time`
/// the inputs' time (they are the commanded motion at it, extrapolated from then). Err names
/// the first that cannot be set; those before it are written. Arrays, not slices: with the
/// lengths known the compiler drops bounds checks (about 50 instructions a step).
#[inline(always)]
fn write_reals<const N: usize>(
    (values, access, inputs): (&mut [f64; N], &[Access; N], Range<usize>),
    (refs, new): (&[u32], &[f64]),
    settable: Settable,
    (inputs_time, time): (&mut f64, f64),
) -> Result<(), (u32, AccessError)> {
    // The usual call: a run of inputs.
    if let Some(run) = consecutive(refs).filter(|run| inputs.start <= run.start && run.end <= inputs.end) {
        for (v, &value) in values[run].iter_mut().zip(new) {
            *v = value;
        }
        *inputs_time = time;
        return Ok(());
    }
    for (&vr, &value) in refs.iter().zip(new) {
        match access.get(vr as usize) {
            // The common case first: an input (Real, settable in every state).
            Some(signal) if signal.role == Role::Input => *inputs_time = time,
            _ => {
                self::settable(access, vr, settable).map_err(|e| (vr, e))?;
            }
        }
        values[vr as usize] = value;
    }
    Ok(())
}

/// Boolean signal `vr` of a model whose signals are `access`: `reachable` or `within_stroke`.
fn boolean(access: &[Access], vr: u32, reachable: bool, outside_stroke: OutsideStroke) -> Result<bool, AccessError> {
    match access.get(vr as usize).map(|signal| signal.key) {
        Some(Key::Reachable) => Ok(reachable),
        Some(Key::WithinStroke) => Ok(outside_stroke.none()),
        Some(_) => Err(AccessError::WrongType(vr)),
        None => Err(AccessError::Unknown(vr)),
    }
}

/// The start of a serialized state: the format's `magic` and the rig's fingerprint.
fn state_header(magic: &[u8], size: usize) -> Vec<u8> {
    let mut bytes = Vec::with_capacity(size);
    bytes.extend_from_slice(magic);
    bytes.extend_from_slice(&psu6_equations::FINGERPRINT.to_le_bytes());
    bytes
}

/// What follows the header of a serialized state, once its format, size and rig are checked.
fn state_body<'a>(bytes: &'a [u8], magic: &[u8], size: usize) -> Result<&'a [u8], String> {
    let Some(rest) = bytes.strip_prefix(magic) else {
        return Err("not this FMU's state format (version)".into());
    };
    if bytes.len() != size {
        return Err(format!("{} bytes, a state of this FMU has {size}", bytes.len()));
    }
    let (fingerprint, rest) = rest.split_at(16);
    if fingerprint != psu6_equations::FINGERPRINT.to_le_bytes() {
        return Err(format!("serialized by an FMU of another rig, not `{}`", psu6_equations::RIG_NAME));
    }
    Ok(rest)
}

/// `N` little-endian numbers from the front of `bytes`, and the rest: signals `first..` of
/// `table`, or with `first` past the table numbers named `beyond`. Each must be finite but the
/// table's inputs (which may be anything `SetReal` accepts).
fn read_numbers<'a, const N: usize>(
    table: &Table,
    bytes: &'a [u8],
    (first, beyond): (usize, &str),
) -> Result<([f64; N], &'a [u8]), String> {
    let inputs = table.range(Key::Pose).start..table.range(Key::Load).end;
    let (floats, rest) = bytes.split_at(8 * N);
    let mut numbers = [0.0; N];
    for (offset, (v, chunk)) in numbers.iter_mut().zip(floats.chunks_exact(8)).enumerate() {
        let index = first + offset;
        *v = f64::from_le_bytes(chunk.try_into().expect("eight bytes"));
        if !v.is_finite() && !inputs.contains(&index) {
            let name = table.name(index).unwrap_or_else(|| beyond.to_string());
            return Err(format!("{name} is {v}"));
        }
    }
    Ok((numbers, rest))
}

/// Flag bytes that must be 0 or 1, as Booleans.
fn read_flags<const N: usize>(bytes: &[u8]) -> Result<[bool; N], String> {
    match bytes.iter().find(|&&f| f > 1) {
        Some(flag) => Err(format!("a flag byte is {flag}, not 0 or 1")),
        None => Ok(std::array::from_fn(|i| bytes[i] == 1)),
    }
}

/// Names a generated error for the log.
fn describe(error: &PoseError) -> String {
    match error {
        PoseError::NonFinite { variable } => format!("input {variable} is not finite"),
        other => other.to_string(),
    }
}

/// A derivative table's columns (by input) for the pose, rate and acceleration inputs (its
/// first 18) of what is computed from the motion extrapolated `lead` seconds: with
/// q + q̇·τ + ½q̈·τ² and q̇ + q̈·τ the rate and acceleration also act through the pose and rate.
fn through_extrapolation<const ROWS: usize>(columns: &mut [[f64; ROWS]], lead: f64) {
    if lead == 0.0 {
        return;
    }
    let (pose, rest) = columns.split_at_mut(6);
    let (rate, acceleration) = rest.split_at_mut(6);
    for k in 0..6 {
        for r in 0..ROWS {
            extrapolate(pose[k][r], (&mut rate[k][r], &mut acceleration[k][r]), lead);
        }
    }
}

/// [`through_extrapolation`] of one output's derivatives by input (a table's row, not its
/// columns).
fn row_through_extrapolation(row: &mut [f64; 24], lead: f64) {
    if lead == 0.0 {
        return;
    }
    let (pose, rest) = row.split_at_mut(6);
    let (rate, acceleration) = rest.split_at_mut(6);
    for k in 0..6 {
        extrapolate(pose[k], (&mut rate[k], &mut acceleration[k]), lead);
    }
}

/// One output's derivatives along a pose input and its rate and acceleration, through the
/// extrapolation: ∂/∂q̇ gains τ·∂/∂q, ∂/∂q̈ gains τ·(½τ·∂/∂q + ∂/∂q̇), the rate's as computed.
#[inline(always)]
fn extrapolate(pose: f64, (rate, acceleration): (&mut f64, &mut f64), lead: f64) {
    let computed_rate = *rate;
    *rate += lead * pose;
    *acceleration += lead * (0.5 * lead * pose + computed_rate);
}

/// The commanded pose and rate `lead` seconds after the inputs' time, the acceleration held.
#[inline(always)]
fn extrapolated(q: &[f64; 6], q_dot: &[f64; 6], q_ddot: &[f64; 6], lead: f64) -> ([f64; 6], [f64; 6]) {
    if lead == 0.0 {
        return (*q, *q_dot);
    }
    (
        std::array::from_fn(|k| q[k] + lead * (q_dot[k] + 0.5 * lead * q_ddot[k])),
        std::array::from_fn(|k| q_dot[k] + lead * q_ddot[k]),
    )
}

/// The unknowns' rows in a derivative table's columns: a trait, so that each kind of list
/// gets its own contraction, with no test of the kind inside the loops.
trait Rows: Copy {
    /// The row of each unknown in turn.
    fn rows(self) -> impl Iterator<Item = usize>;

    /// `out` = s·(the rows of `column`), or `out` += that.
    #[inline(always)]
    fn scaled_into(self, column: &[f64], s: f64, out: &mut [f64], accumulate: bool) {
        scaled(self.rows().map(|row| column[row]), s, out, accumulate);
    }

    /// Σ seedᵢ·(row i of `column`), in order.
    #[inline(always)]
    fn dot(self, column: &[f64], seed: &[f64]) -> f64 {
        self.rows().zip(seed).map(|(row, s)| column[row] * s).sum()
    }
}

/// Rows one after the other, from the first: a slice of each column, whose loops vectorize.
#[derive(Clone, Copy)]
struct Run(usize);

impl Rows for Run {
    fn rows(self) -> impl Iterator<Item = usize> {
        self.0..
    }

    #[inline(always)]
    fn scaled_into(self, column: &[f64], s: f64, out: &mut [f64], accumulate: bool) {
        scaled(column[self.0..self.0 + out.len()].iter().copied(), s, out, accumulate);
    }
}

/// `out` = s·`values`, or `out` += that.
#[inline(always)]
fn scaled(values: impl Iterator<Item = f64>, s: f64, out: &mut [f64], accumulate: bool) {
    if accumulate {
        out.iter_mut().zip(values).for_each(|(o, v)| *o += v * s);
    } else {
        out.iter_mut().zip(values).for_each(|(o, v)| *o = v * s);
    }
}

/// Rows remembered for a list of unknowns.
impl Rows for &[u8] {
    fn rows(self) -> impl Iterator<Item = usize> {
        self.iter().map(|&row| usize::from(row))
    }
}

/// Rows looked up at each call (more unknowns than are remembered).
#[derive(Clone, Copy)]
struct LookedUp<'a, const N: usize>(&'a [u32], &'a Places<N>);

impl<const N: usize> Rows for LookedUp<'_, N> {
    fn rows(self) -> impl Iterator<Item = usize> {
        self.0.iter().map(|&vr| usize::from(self.1.of(vr)))
    }
}

/// `sensitivity` = ∂unknowns/∂knowns · `seed` (or with `adjoint` its transpose applied), from a
/// derivative table stored by column (input): the knowns' columns, the unknowns' rows of each.
#[inline(always)]
fn contract<const ROWS: usize, const N: usize>(
    table: &[[f64; ROWS]],
    rows: impl Rows,
    (columns, knowns): (&Places<N>, &[u32]),
    (seed, sensitivity): (&[f64], &mut [f64]),
    adjoint: bool,
) {
    let column = |vr: u32| &table[usize::from(columns.of(vr))][..];
    if adjoint {
        for (out, &known) in sensitivity.iter_mut().zip(knowns) {
            *out = rows.dot(column(known), seed);
        }
        return;
    }
    // A column at a time: an importer builds a Jacobian from calls with one known each.
    let mut terms = knowns.iter().zip(seed);
    let Some((&known, &s)) = terms.next() else {
        sensitivity.fill(0.0);
        return;
    };
    rows.scaled_into(column(known), s, sensitivity, false);
    for (&known, &s) in terms {
        rows.scaled_into(column(known), s, sensitivity, true);
    }
}

/// A model's cache (what it keeps to save work, not state): two models that differ in their
/// caches alone are equal. Read through it as the value it holds.
#[derive(Clone, Copy, Debug, Default)]
struct Cache<T>(T);

impl<T> PartialEq for Cache<T> {
    fn eq(&self, _: &Cache<T>) -> bool {
        true
    }
}

impl<T> std::ops::Deref for Cache<T> {
    type Target = T;
    fn deref(&self) -> &T {
        &self.0
    }
}

impl<T> std::ops::DerefMut for Cache<T> {
    fn deref_mut(&mut self) -> &mut T {
        &mut self.0
    }
}

/// The unknowns' rows in a derivative table, with the last list asked for remembered: an
/// importer builds a Jacobian one known at a time with the same unknowns, and comparing the
/// list costs less than looking up and checking each reference again.
#[derive(Clone, Copy, Debug)]
struct RowsOf {
    refs: [u32; ROWS_REMEMBERED],
    rows: [u8; ROWS_REMEMBERED],
    len: usize,
    /// The remembered rows follow each other (all the outputs in order, say): they are read
    /// as one slice of the table.
    consecutive: bool,
}

/// The longest list of unknowns remembered (a longer one is looked up each time).
const ROWS_REMEMBERED: usize = 64;

impl Default for RowsOf {
    fn default() -> Self {
        RowsOf { refs: [0; ROWS_REMEMBERED], rows: [NONE; ROWS_REMEMBERED], len: 0, consecutive: false }
    }
}

impl RowsOf {
    /// Checks the unknowns (unless they are the list checked last) and then the knowns, naming
    /// the first that has no row or column (`what` says what each must be), and remembers the
    /// unknowns' rows. Inlined, as [`RowsOf::contract`]: an importer's Jacobian is a call per
    /// known, and passing these tuples to a call cost more than the work.
    #[inline(always)]
    fn check<const N: usize>(
        &mut self,
        (rows, columns): (&Places<N>, &Places<N>),
        (unknowns, knowns): (&[u32], &[u32]),
        (names, what): (&Table, [&str; 2]),
    ) -> Result<(), String> {
        if &self.refs[..self.len] != unknowns {
            unknown_reference(rows, unknowns, names, what[0])?;
            if unknowns.len() <= ROWS_REMEMBERED {
                self.refs[..unknowns.len()].copy_from_slice(unknowns);
                for (row, &vr) in self.rows.iter_mut().zip(unknowns) {
                    *row = rows.of(vr);
                }
                self.len = unknowns.len();
                let first = usize::from(self.rows[0]);
                self.consecutive = !unknowns.is_empty()
                    && self.rows[..self.len].iter().zip(first..).all(|(&row, expected)| usize::from(row) == expected);
            }
        }
        unknown_reference(columns, knowns, names, what[1])
    }

    /// [`contract`] for lists [`RowsOf::check`] has passed.
    #[inline(always)]
    fn contract<const ROWS: usize, const N: usize>(
        &self,
        table: &[[f64; ROWS]],
        (rows, columns): (&Places<N>, &Places<N>),
        (unknowns, knowns): (&[u32], &[u32]),
        (seed, sensitivity): (&[f64], &mut [f64]),
        adjoint: bool,
    ) {
        // Every row in order for one known: an importer's Jacobian, a column a call. Products of
        // fixed size, without the general loop's tests of length and overlap (a fifth of the call).
        let every_row = unknowns.len() == ROWS && self.consecutive && self.rows[0] == 0;
        if let (true, false, [known], [s], Ok(out)) =
            (every_row, adjoint, knowns, seed, <&mut [f64; ROWS]>::try_from(&mut *sensitivity))
        {
            let column = &table[usize::from(columns.of(*known))];
            // Read whole before the first write: the products then vectorize.
            let products: [f64; ROWS] = std::array::from_fn(|r| column[r] * s);
            *out = products;
            return;
        }
        let knowns = (columns, knowns);
        if unknowns.len() > ROWS_REMEMBERED {
            contract(table, LookedUp(unknowns, rows), knowns, (seed, sensitivity), adjoint);
        } else if self.consecutive {
            contract(table, Run(usize::from(self.rows[0])), knowns, (seed, sensitivity), adjoint);
        } else {
            contract(table, &self.rows[..unknowns.len()], knowns, (seed, sensitivity), adjoint);
        }
    }
}

/// Per value reference, its row or column in a derivative table, or `NONE`. The last entry,
/// one past the last reference, is `NONE` and answers for every larger one: a lookup is a
/// load, with no branch.
struct Places<const N: usize>([u8; N]);

impl<const N: usize> Places<N> {
    /// `rows_or_columns[vr]` for each value reference, the rest `NONE`.
    const fn new<const SIGNALS: usize>(rows_or_columns: [u8; SIGNALS]) -> Places<N> {
        assert!(N == SIGNALS + 1);
        let mut places = [NONE; N];
        let mut vr = 0;
        while vr < SIGNALS {
            places[vr] = rows_or_columns[vr];
            vr += 1;
        }
        Places(places)
    }

    #[inline(always)]
    fn of(&self, vr: u32) -> u8 {
        self.0[(vr as usize).min(N - 1)]
    }
}

/// The first of `refs` that `places` has no row or column for (`NONE`), named. Inlined, the
/// naming out of line: every derivative call checks its references.
#[inline]
fn unknown_reference<const N: usize>(
    places: &Places<N>,
    refs: &[u32],
    names: &Table,
    what: &str,
) -> Result<(), String> {
    // Without a branch per reference: the usual call names only valid ones. One reference
    // (a Jacobian's known, a column a call) without the loop's setup.
    let valid = match refs {
        [vr] => places.of(*vr) != NONE,
        _ => refs.iter().fold(true, |valid, &vr| valid & (places.of(vr) != NONE)),
    };
    if valid {
        return Ok(());
    }
    Err(name_unknown_reference(places, refs, names, what))
}

#[cold]
#[inline(never)]
fn name_unknown_reference<const N: usize>(places: &Places<N>, refs: &[u32], names: &Table, what: &str) -> String {
    let vr = *refs.iter().find(|&&vr| places.of(vr) == NONE).expect("one is invalid");
    let name = names.name(vr as usize).map_or_else(|| format!("value reference {vr}"), |n| format!("`{n}`"));
    format!("{name} is not {what}")
}

/// No row or column in a derivative table.
const NONE: u8 = u8::MAX;

/// The first non-finite input named, before the motion is extrapolated (which would spread a
/// NaN rate into the pose and name the pose). Inlined, so that the table's ranges are constants.
#[inline(always)]
fn check_inputs(table: &Table, values: &[f64]) -> Result<(), String> {
    use signals::Key;
    if signals::all_finite_summed(&values[table.range(Key::Pose).start..table.range(Key::Load).end]) {
        return Ok(());
    }
    let groups =
        [Key::Pose, Key::PoseRate, Key::PoseAcceleration, Key::Load].map(|key| (key, &values[table.range(key)]));
    match table.first_non_finite(&groups) {
        Some((name, _)) => Err(format!("input {name} is not finite")),
        None => Ok(()),
    }
}

/// Which sliders are outside their stroke, one bit per slider (bit i for slider i + 1): a
/// mask, so that tracking it in a step is a few comparisons and no byte packing.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct OutsideStroke(u8);

impl OutsideStroke {
    pub fn from_flags(flags: [bool; 6]) -> OutsideStroke {
        OutsideStroke(flags.iter().rev().fold(0, |mask, &outside| mask << 1 | u8::from(outside)))
    }

    pub fn flags(self) -> [bool; 6] {
        std::array::from_fn(|i| self.0 >> i & 1 == 1)
    }

    pub fn none(self) -> bool {
        self.0 == 0
    }
}

/// Each slider's stroke as bounds, ±∞ for a slider without one: no slider position (never
/// NaN, the outputs are checked first) is outside those.
const STROKE_BOUNDS: ([f64; 6], [f64; 6]) = {
    let (mut low, mut high) = ([f64::NEG_INFINITY; 6], [f64::INFINITY; 6]);
    let mut i = 0;
    while i < 6 {
        if let Some([l, h]) = psu6_equations::STROKES[i] {
            (low[i], high[i]) = (l, h);
        }
        i += 1;
    }
    (low, high)
};

/// Updates which sliders are outside their stroke; a notice for those that just left it.
#[inline(always)]
fn track_stroke(outside_stroke: &mut OutsideStroke, time: f64, s: &[f64; 6]) -> Option<String> {
    let (low, high) = STROKE_BOUNDS;
    let mut outside = 0;
    for i in 0..6 {
        outside |= u8::from((s[i] < low[i]) | (s[i] > high[i])) << i;
    }
    let left = std::mem::replace(outside_stroke, OutsideStroke(outside));
    // The usual case, no slider just left its stroke, builds no text.
    if outside & !left.0 != 0 {
        Some(stroke_notice(time, s, &outside_stroke.flags(), &left.flags()))
    } else {
        None
    }
}

/// The notice for the sliders that are `outside` their stroke and were not before (`left`).
#[cold]
#[inline(never)]
fn stroke_notice(time: f64, s: &[f64; 6], outside: &[bool; 6], left: &[bool; 6]) -> String {
    let mut text = format!("at t = {}:", psu6_model::display_time(time));
    for (i, stroke) in psu6_equations::STROKES.iter().enumerate() {
        if let (Some(stroke @ [low, high]), true, false) = (stroke, outside[i], left[i]) {
            let (slider, beyond, s) = (i + 1, psu6_model::geometry::stroke_excess(*stroke, s[i]), s[i]);
            let _ = std::fmt::Write::write_fmt(
                &mut text,
                format_args!(" slider {slider} is {beyond:.6} m outside its stroke [{low}, {high}] m (s = {s:.6} m);"),
            );
        }
    }
    format!("{text} within_stroke is false")
}

/// The platform parameters' plausibility, naming the parameters.
fn check_platform(values: &[f64; 10]) -> Result<(), String> {
    let platform = PlatformInertia::from_values(values);
    platform.validate().map_err(|(key, message)| {
        let names = signals::rigid::TABLE.names(signals::Key::Platform);
        let names = match key {
            "mass" => names[0].clone(),
            "com" => names[1..4].join(", "),
            _ => names[4..].join(", "),
        };
        format!("{names}: {message}")
    })
}

#[cfg(test)]
mod tests {
    use super::{consecutive, track_stroke, OutsideStroke, STROKE_BOUNDS};

    #[test]
    fn the_stroke_mask_keeps_each_slider_and_notices_only_a_slider_that_just_left() {
        for bits in 0..64u8 {
            let flags: [bool; 6] = std::array::from_fn(|i| bits >> i & 1 == 1);
            assert_eq!(OutsideStroke::from_flags(flags).flags(), flags);
            assert_eq!(OutsideStroke::from_flags(flags).none(), bits == 0);
        }
        let (low, high) = STROKE_BOUNDS;
        let inside: [f64; 6] = std::array::from_fn(|i| match psu6_equations::STROKES[i] {
            Some([l, h]) => 0.5 * (l + h),
            None => 0.0,
        });
        assert!(psu6_equations::STROKES.iter().any(Option::is_some), "the default rig has strokes");
        let mut outside = OutsideStroke::default();
        assert_eq!(track_stroke(&mut outside, 0.0, &inside), None);
        for i in (0..6).filter(|&i| psu6_equations::STROKES[i].is_some()) {
            for beyond in [low[i] - 1e-9, high[i] + 1e-9] {
                let mut s = inside;
                s[i] = beyond;
                let notice = track_stroke(&mut outside, 1.0, &s).expect("a notice");
                assert!(notice.contains(&format!("slider {} is", i + 1)), "{notice}");
                assert_eq!(outside.flags().iter().filter(|&&f| f).count(), 1);
                // Still outside: no second notice; back inside: none either.
                assert_eq!(track_stroke(&mut outside, 2.0, &s), None);
                assert_eq!(track_stroke(&mut outside, 3.0, &inside), None);
                assert!(outside.none());
            }
        }
    }

    #[test]
    fn consecutive_references_are_a_run_and_a_wrap_past_the_last_reference_is_not() {
        assert_eq!(consecutive(&[5, 6, 7]), Some(5..8));
        assert_eq!(consecutive(&[u32::MAX]), Some(u32::MAX as usize..u32::MAX as usize + 1));
        for not_a_run in [&[][..], &[5, 7], &[6, 5], &[5, 6, 6], &[u32::MAX, 0], &[u32::MAX - 1, u32::MAX, 0]] {
            assert_eq!(consecutive(not_a_run), None, "{not_a_run:?}");
        }
    }
}
