//! The rigid model: inputs and parameters in, slider motion and forces out, through the
//! generated Lagrange code. Values are addressed by their index in the rigid model's signal
//! table (which the FMUs use as value references).

use super::{
    avx_dispatched_method, boolean, check_inputs, check_platform, describe, extrapolated, read_flags, read_numbers,
    real_signal, state_body, state_header, track_stroke, AccessError, Cache, OutsideStroke, Places, RowsOf, Settable,
    NONE,
};
use nalgebra::Matrix6;
use psu6_equations::kernel::condition;
use psu6_equations::Solution;
use psu6_model::signals::rigid::{self, TABLE};
use psu6_model::signals::{all_finite_arrays, Access, Key};

/// The outputs the generated code returns, in table order (`jacobian_condition` comes from the
/// Jacobian when it is read).
const OUTPUTS: [Key; 4] = [Key::SliderPosition, Key::SliderVelocity, Key::SliderAcceleration, Key::SliderForce];

/// The whole state of one instance's rigid model (copied for FMU states).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidModel {
    /// Every Real signal by index: time, inputs, the last valid outputs, parameters (the Boolean
    /// `reachable`'s slot is unused).
    values: [f64; rigid::SIGNALS],
    reachable: bool,
    /// Which sliders were outside their stroke at the last valid evaluation.
    outside_stroke: OutsideStroke,
    /// The Jacobian of the last valid evaluation, and whether `values` holds its condition
    /// number yet (it is computed when read, or when the cheap bound cannot clear the pose).
    jacobian: [[f64; 6]; 6],
    condition_known: bool,
    inverse: Cache<InverseWithTheSolve>,
    /// Whether `buffer` and `condition_gradient` hold the derivatives of the current inputs,
    /// parameters and time (computed when first asked for): false from any change of those
    /// until they are computed again.
    derivatives_known: bool,
    /// Where `evaluate_derivatives` writes (8 kB, kept, so that no Jacobian zeroes a buffer
    /// first), with the derivatives through the extrapolation: a column of an importer's
    /// Jacobian is read from it.
    buffer: Cache<psu6_equations::Derivatives>,
    /// ∂κ/∂u, through the extrapolation as `buffer`.
    condition_gradient: Cache<[f64; 24]>,
    /// Whether an extrapolation wrote `buffer`'s motion where `evaluate_derivatives` never
    /// writes (the derivatives that are zero for every input, ∂s/∂q̇ among them): it holds
    /// zeros there again before the next evaluation.
    motion_extrapolated: Cache<bool>,
    /// The derivatives as one table, copied from `buffer` when a call other than a column of
    /// every output first needs it.
    table: Cache<Option<OutputDerivatives>>,
    rows_of: Cache<RowsOf>,
    /// Inputs or parameters changed since the last evaluation.
    dirty: bool,
    /// When the inputs were last set: the outputs are those of the commanded motion
    /// extrapolated from then to the current time (a co-simulation step, or model exchange's
    /// time advancing between two sets of the inputs).
    inputs_time: f64,
}

impl Default for RigidModel {
    fn default() -> Self {
        let mut values = [0.0; rigid::SIGNALS];
        TABLE.write(&mut values, Key::Platform, &psu6_equations::PLATFORM_DEFAULT);
        values[rigid::MAX_JACOBIAN_CONDITION] = psu6_model::kinematics::DEFAULT_MAX_JACOBIAN_CONDITION;
        RigidModel {
            values,
            reachable: false,
            outside_stroke: OutsideStroke::default(),
            // Before a valid evaluation the output reads 0, like the others.
            jacobian: [[0.0; 6]; 6],
            condition_known: true,
            inverse: Cache::default(),
            derivatives_known: false,
            buffer: Cache(psu6_equations::Derivatives::ZERO),
            condition_gradient: Cache([0.0; 24]),
            motion_extrapolated: Cache(false),
            table: Cache(None),
            rows_of: Cache::default(),
            dirty: true,
            inputs_time: 0.0,
        }
    }
}

/// J⁻ᵀ formed with the force solve, for the condition number. An importer that read κ after
/// one evaluation will likely read it after the next, and the solve's own elimination gives the
/// inverse for a fraction of a separate one (the same bits).
#[derive(Clone, Copy, Debug, Default)]
struct InverseWithTheSolve {
    /// κ was read since `update` last evaluated: its next evaluation forms J⁻ᵀ with the solve.
    wanted: bool,
    /// J⁻ᵀ of the last valid evaluation, where it formed it (and it did not overflow).
    of_the_jacobian: Option<[[f64; 6]; 6]>,
}

/// The generated functions' arguments at the model's time.
struct Arguments<'a> {
    q: [f64; 6],
    q_dot: [f64; 6],
    q_ddot: &'a [f64; 6],
    load: &'a [f64; 6],
    platform: &'a [f64; 10],
}

impl Arguments<'_> {
    /// From the model's `values`, its inputs set at `inputs_time` (a function of the two fields,
    /// so that the model's other fields stay free to borrow).
    #[inline(always)]
    fn of(values: &[f64; rigid::SIGNALS], inputs_time: f64) -> Arguments<'_> {
        let group = |key| -> &[f64; 6] { values[TABLE.range(key)].first_chunk().expect("six members") };
        let (q, q_dot, q_ddot) = (group(Key::Pose), group(Key::PoseRate), group(Key::PoseAcceleration));
        let (q, q_dot) = extrapolated(q, q_dot, q_ddot, values[rigid::TIME] - inputs_time);
        let platform = values[TABLE.range(Key::Platform)].first_chunk().expect("ten members");
        Arguments { q, q_dot, q_ddot, load: group(Key::Load), platform }
    }
}

/// ∂y/∂u of the 25 Real outputs y (slider positions, velocities, accelerations, forces, the
/// condition number) for the 24 inputs u, in table order, by input: `[u][y]`, so that a
/// directional derivative along one input reads a slice.
#[derive(Clone, Copy, Debug, PartialEq)]
struct OutputDerivatives([[f64; 25]; 24]);

impl OutputDerivatives {
    /// The table of the derivatives in `d` and κ's `condition_gradient`.
    fn of(d: &psu6_equations::Derivatives, condition_gradient: &[f64; 24]) -> OutputDerivatives {
        let mut table = OutputDerivatives([[0.0; 25]; 24]);
        for (u, column) in table.0.iter_mut().enumerate() {
            Column::of(d, condition_gradient, u).scaled_into(1.0, column);
        }
        table
    }
}

/// ∂(the 25 Real outputs)/∂(input `u`), read where the derivatives keep it.
pub struct Column<'a> {
    derivatives: &'a psu6_equations::Derivatives,
    condition_gradient: &'a [f64; 24],
    u: usize,
}

impl Column<'_> {
    #[inline(always)]
    fn of<'a>(derivatives: &'a psu6_equations::Derivatives, condition_gradient: &'a [f64; 24], u: usize) -> Column<'a> {
        Column { derivatives, condition_gradient, u }
    }

    /// The column times `seed` into `out`, in [`ROWS`]' order.
    #[inline(always)]
    pub fn scaled_into(&self, seed: f64, out: &mut [f64; 25]) {
        let (d, u) = (self.derivatives, self.u);
        // Every product before the first write, so that they vectorize (`out` might overlap
        // what is read, for all the compiler knows once this is inlined).
        let mut products = [0.0; 25];
        for (p, x) in products.iter_mut().zip(&d.motion[u]) {
            *p = x * seed;
        }
        for (p, row) in products[18..].iter_mut().zip(&d.force_derivatives) {
            *p = row[u] * seed;
        }
        products[24] = self.condition_gradient[u] * seed;
        *out = products;
    }
}

/// ∂κ/∂q_k = κ·((J·v₁)ᵀ·∂J·v₁/σ₁² − (J·v₆)ᵀ·∂J·v₆/σ₆²), v the unit right singular vectors of
/// the largest and smallest singular values (where they are simple).
/// Inlined into `compute_derivatives`'s AVX build, the SVD out of line.
#[inline(always)]
fn condition_gradient(d: &psu6_equations::Derivatives) -> (Option<f64>, [f64; 6]) {
    let (jacobian, derivatives) = (&d.solution.jacobian, &d.jacobian_derivatives);
    let vectors = condition::condition_number_with_vectors_from(jacobian, &d.jacobian_inverse_transposed);
    let certified = vectors.map(|v| v.condition);
    let condition::Extremes { condition, largest: (largest_squared, largest), smallest: (smallest_squared, smallest) } =
        vectors.unwrap_or_else(|| condition_with_vectors_by_svd(jacobian));
    // (J·v)ᵀ·∂J·v = Σ_rc (J·v)_r·v_c·∂J_rc: one weight matrix for both terms, then a sum of 36
    // products for each k. σ² comes with v: no sum waits for J·v. J·v₁ and J·v₆ side by
    // side, each row's six products summed as pairs.
    let scales = [condition / largest_squared, condition / smallest_squared];
    let mut on = [[0.0; 2]; 6];
    for (on, row) in on.iter_mut().zip(jacobian) {
        let p: [[f64; 2]; 6] = std::array::from_fn(|c| [row[c] * largest[c], row[c] * smallest[c]]);
        let add = |a: [f64; 2], b: [f64; 2]| [a[0] + b[0], a[1] + b[1]];
        let sum = add(add(add(p[0], p[1]), add(p[2], p[3])), add(p[4], p[5]));
        *on = [scales[0] * sum[0], scales[1] * sum[1]];
    }
    let mut weights = [[0.0; 6]; 6];
    for (w, on) in weights.iter_mut().zip(&on) {
        for c in 0..6 {
            w[c] = on[0] * largest[c] - on[1] * smallest[c];
        }
    }
    // ∂J_rc/∂q_k = ∂J_rk/∂q_c (J = ∂s/∂q): the gradient is Σ_rc W_rc·(row r of ∂J/∂q_c), a sum
    // of 36 rows of six, side by side in k, with no sums across lanes; as three sums of 12
    // rows (r mod 3), so that each addition waits for 12 others, not 36.
    let mut sums = [[0.0; 6]; 3];
    for (c, dj) in derivatives.iter().enumerate() {
        for (r, row) in dj.iter().enumerate() {
            let w = weights[r][c];
            for (s, d) in sums[r % 3].iter_mut().zip(row) {
                *s += w * d;
            }
        }
    }
    let gradient: [f64; 6] = std::array::from_fn(|k| (sums[0][k] + sums[1][k]) + sums[2][k]);
    (certified, gradient)
}

/// κ, σ_max² and σ_min² and their unit right singular vectors by nalgebra's SVD, where the
/// kernel's certified method gives none (close or repeated singular values).
#[cold]
#[inline(never)]
fn condition_with_vectors_by_svd(jacobian: &[[f64; 6]; 6]) -> condition::Extremes {
    let svd = nalgebra::SVD::new(Matrix6::from_fn(|i, j| jacobian[i][j]), false, true);
    let v_t = svd.v_t.expect("asked for");
    let (imax, imin) = (svd.singular_values.imax(), svd.singular_values.imin());
    let (largest, smallest) = (svd.singular_values[imax], svd.singular_values[imin]);
    let row = |i: usize| std::array::from_fn(|k| v_t[(i, k)]);
    condition::Extremes {
        condition: largest / smallest,
        largest: (largest * largest, row(imax)),
        smallest: (smallest * smallest, row(imin)),
    }
}

// The slider outputs are adjacent in the table, in the rows' order.
const _: () = {
    let keys = [Key::SliderPosition, Key::SliderVelocity, Key::SliderAcceleration, Key::SliderForce];
    let mut k = 1;
    while k < keys.len() {
        assert!(TABLE.range(keys[k - 1]).end == TABLE.range(keys[k]).start);
        k += 1;
    }
};

/// Per value reference, its row in [`OutputDerivatives`] (outputs) or its column (inputs);
/// `NONE` for the others. Tables, so that a directional derivative's lookups cost an index.
const ROWS: Places<{ rigid::SIGNALS + 1 }> = Places::new({
    let sliders = TABLE.range(Key::SliderPosition).start..TABLE.range(Key::SliderForce).end;
    let mut rows = [NONE; rigid::SIGNALS];
    let mut vr = sliders.start;
    while vr < sliders.end {
        rows[vr] = (vr - sliders.start) as u8;
        vr += 1;
    }
    rows[rigid::JACOBIAN_CONDITION] = 24;
    rows
});
const COLUMNS: Places<{ rigid::SIGNALS + 1 }> = Places::new({
    let mut columns = [NONE; rigid::SIGNALS];
    let mut vr = rigid::INPUTS.start;
    while vr < rigid::INPUTS.end {
        columns[vr] = (vr - rigid::INPUTS.start) as u8;
        vr += 1;
    }
    columns
});

// A column is an input's reference less the first input's.
const _: () = {
    let mut vr = 0;
    while vr < rigid::SIGNALS {
        assert!(
            COLUMNS.0[vr]
                == if vr >= rigid::INPUTS.start && vr < rigid::INPUTS.start + 24 {
                    (vr - rigid::INPUTS.start) as u8
                } else {
                    NONE
                }
        );
        vr += 1;
    }
};

/// The value references of [`ROWS`]' rows, in order: the unknowns of an importer's Jacobian.
pub(crate) const EVERY_OUTPUT: [u32; 25] = {
    let mut refs = [0; 25];
    let mut vr = 0;
    while vr < rigid::SIGNALS {
        if ROWS.0[vr] != NONE {
            refs[ROWS.0[vr] as usize] = vr as u32;
        }
        vr += 1;
    }
    refs
};

const REALS_BEFORE: [u16; rigid::SIGNALS + 1] = super::reals_before(&RigidModel::ACCESS);

/// Why an output of `outputs` (in [`OUTPUTS`]' order) is not finite: a non-finite platform
/// value, which the checked evaluation names, or inputs so large that the results overflow.
#[cold]
fn non_finite_output(outputs: &[&[f64; 6]; 4], a: &Arguments) -> String {
    let groups: [(Key, &[f64]); 4] = std::array::from_fn(|i| (OUTPUTS[i], &outputs[i][..]));
    let name = TABLE.first_non_finite(&groups).map(|(name, _)| name).unwrap_or_default();
    match psu6_equations::evaluate(&a.q, &a.q_dot, a.q_ddot, a.load, a.platform) {
        Err(e) => describe(&e),
        Ok(_) => format!("output {name} overflowed: the inputs are too large"),
    }
}

/// The exact 2-norm condition number: the kernel's certified method (from J⁻ᵀ where the solve
/// gave it), or an SVD where it finds no certificate (a Jacobian too near singular for its
/// inverse to be trusted).
fn condition_number(jacobian: &[[f64; 6]; 6], inverse_transposed: Option<&[[f64; 6]; 6]>) -> f64 {
    match inverse_transposed {
        Some(inverse) => condition::condition_number_from(jacobian, inverse),
        None => condition::condition_number(jacobian),
    }
    .unwrap_or_else(|| psu6_model::kinematics::condition_number(&Matrix6::from_fn(|i, j| jacobian[i][j])))
}

impl RigidModel {
    pub fn time(&self) -> f64 {
        self.values[rigid::TIME]
    }

    pub fn set_time(&mut self, time: f64) {
        self.values[rigid::TIME] = time;
        self.dirty = true;
        self.derivatives_known = false;
    }

    /// The start time: the inputs are the motion at it.
    pub fn start_at(&mut self, time: f64) {
        self.set_time(time);
        self.inputs_time = time;
    }

    /// A co-simulation step to `time`: the outputs are those of the commanded motion
    /// extrapolated over the step (the inputs held are the motion at the step's start).
    pub fn step_to(&mut self, time: f64) {
        self.set_time(time);
    }

    pub fn reachable(&self) -> bool {
        self.reachable
    }

    #[inline]
    pub fn up_to_date(&self) -> bool {
        !self.dirty
    }

    pub fn within_stroke(&self) -> bool {
        self.outside_stroke.none()
    }

    /// Recomputes the outputs if anything changed. When that evaluation fails the Real outputs
    /// keep their last valid values, `reachable` is false and the message names the input or chain.
    /// A valid evaluation that takes a slider out of its stroke gives a notice naming the slider
    /// and by how much, once per excursion. Inlined: most calls find nothing to do.
    #[inline]
    pub fn update(&mut self) -> Result<Option<String>, String> {
        if !self.dirty {
            return Ok(None);
        }
        self.evaluate()
    }

    avx_dispatched_method! {
        #[inline]
        fn evaluate / evaluate_avx => evaluate_baseline (&mut self) -> Result<Option<String>, String>
    }

    #[inline(always)]
    fn evaluate_baseline(&mut self) -> Result<Option<String>, String> {
        self.dirty = false;
        self.reachable = false;
        check_inputs(&TABLE, &self.values)?;
        let with_inverse = std::mem::take(&mut self.inverse.wanted);
        let a = self.arguments();
        // Unchecked: the inputs were checked just above, the platform when initialization ended
        // (a non-finite one set before then shows as a non-finite output, named below).
        let (q, q_dot, q_ddot, load, platform) = (&a.q, &a.q_dot, a.q_ddot, a.load, a.platform);
        if with_inverse {
            match &psu6_equations::evaluate_with_inverse_unchecked(q, q_dot, q_ddot, load, platform) {
                Ok((solution, inverse)) => self.accept(Some(solution), inverse.as_ref()),
                Err(e) => Err(describe(e)),
            }
        } else {
            match &psu6_equations::evaluate_unchecked(q, q_dot, q_ddot, load, platform) {
                Ok(solution) => self.accept(Some(solution), None),
                Err(e) => Err(describe(e)),
            }
        }
    }

    /// Takes a solution of the inputs (None: the one `evaluate_derivatives` wrote to `buffer`),
    /// with J⁻ᵀ where the solve formed it, as the outputs, unless it is too near a singularity
    /// or not finite (then Err, and nothing changes); the stroke notice, if any.
    #[inline(always)]
    fn accept(
        &mut self,
        solution: Option<&Solution>,
        inverse_transposed: Option<&[[f64; 6]; 6]>,
    ) -> Result<Option<String>, String> {
        // Read where it is: a copy of the buffer's (488 bytes) was a call of memcpy.
        let Solution { s, s_dot, s_ddot, jacobian, determinant, forces } = solution.unwrap_or(&self.buffer.solution);
        let determinant = *determinant;
        // The exact condition number only where the bound cannot clear the pose.
        let largest = self.values[rigid::MAX_JACOBIAN_CONDITION];
        let condition = (condition::condition_bound(jacobian, determinant) > largest)
            .then(|| condition_number(jacobian, inverse_transposed));
        if let Some(condition) = condition.filter(|c| c.is_nan() || *c > largest) {
            return Err(format!(
                "the Jacobian condition number {condition:.4e} exceeds max_jacobian_condition = {largest:e}: the pose is too near a singularity"
            ));
        }
        let outputs = [s, s_dot, s_ddot, forces];
        // Finite inputs can still overflow (rates of 1e200, say): never report that as valid.
        if !all_finite_arrays(&outputs) {
            return Err(non_finite_output(&outputs, &self.arguments()));
        }
        for (key, group) in OUTPUTS.iter().zip(outputs) {
            TABLE.write(&mut self.values, *key, group);
        }
        // In two halves: each is copied inline, the whole (288 bytes) by a call to memcpy.
        self.jacobian[..3].copy_from_slice(&jacobian[..3]);
        self.jacobian[3..].copy_from_slice(&jacobian[3..]);
        self.inverse.of_the_jacobian = inverse_transposed.copied();
        self.condition_known = condition.is_some();
        self.derivatives_known = false;
        if let Some(condition) = condition {
            self.values[rigid::JACOBIAN_CONDITION] = condition;
        }
        self.reachable = true;
        let time = self.time();
        Ok(track_stroke(&mut self.outside_stroke, time, s))
    }

    /// What the generated functions read: the commanded motion extrapolated from the inputs'
    /// time to now, the acceleration, the load and the platform (borrowed where they are, not
    /// copied: this is the step's hot path).
    #[inline(always)]
    fn arguments(&self) -> Arguments<'_> {
        Arguments::of(&self.values, self.inputs_time)
    }

    /// ∂(output `unknowns`)/∂(input `knowns`) times `seed` (one per known), into `sensitivity`
    /// (one per unknown): FMI's directional derivative. `adjoint` swaps the roles: `seed` per
    /// unknown, `sensitivity` per known, the transposed Jacobian applied. An evaluation it makes
    /// puts its stroke notice, if any, in `notice`.
    #[inline]
    pub fn derivative(
        &mut self,
        (unknowns, knowns): (&[u32], &[u32]),
        (seed, sensitivity): (&[f64], &mut [f64]),
        adjoint: bool,
        notice: &mut Option<String>,
    ) -> Result<(), String> {
        // Checked first, so that an error leaves `sensitivity` alone; no allocation.
        let what = [
            "a Real output (derivatives are of the outputs)",
            "an input (derivatives are with respect to the 24 inputs)",
        ];
        self.rows_of.check((&ROWS, &COLUMNS), (unknowns, knowns), (&TABLE, what))?;
        if !self.derivatives_known {
            self.compute_derivatives(notice)?;
        }
        // The first column of an importer's Jacobian (the call that found the derivatives to
        // compute) as the others, without the table.
        if let (false, [known], [seed], Ok(out)) =
            (adjoint, knowns, seed, <&mut [f64; 25]>::try_from(&mut *sensitivity))
        {
            if let Some(column) = self.current_column(unknowns, *known) {
                column.scaled_into(*seed, out);
                return Ok(());
            }
        }
        let (buffer, gradient) = (&self.buffer, &self.condition_gradient);
        let table = self.table.get_or_insert_with(|| OutputDerivatives::of(buffer, gradient));
        self.rows_of.contract(&table.0, (&ROWS, &COLUMNS), (unknowns, knowns), (seed, sensitivity), adjoint);
        Ok(())
    }

    /// ∂(every Real output, in [`ROWS`]' order)/∂`known` if `unknowns` lists those outputs in
    /// that order and the derivatives are current: a column of an importer's Jacobian, which
    /// needs none of [`RigidModel::derivative`]'s checks of lists. None for anything else.
    #[inline(always)]
    pub fn current_column(&self, unknowns: &[u32], known: u32) -> Option<Column<'_>> {
        let unknowns: &[u32; 25] = unknowns.try_into().ok()?;
        // Without a branch per reference, and without a call to bcmp: as 64-bit words, which the
        // AVX build compares 256 bits at a time.
        let word = |refs: &[u32; 25], k: usize| u64::from(refs[2 * k]) | u64::from(refs[2 * k + 1]) << 32;
        let differences = (0..12)
            .fold(u64::from(unknowns[24] ^ EVERY_OUTPUT[24]), |d, k| d | (word(unknowns, k) ^ word(&EVERY_OUTPUT, k)));
        // The inputs' references follow each other, in the columns' order (asserted below).
        let u = known.wrapping_sub(rigid::INPUTS.start as u32) as usize;
        if differences != 0 || !self.derivatives_known || u >= 24 {
            return None;
        }
        Some(Column::of(&self.buffer, &self.condition_gradient, u))
    }

    avx_dispatched_method! {
        /// With AVX where the CPU has it, as `update`: κ's reduction and gradient, inlined, are
        /// then 32-byte operations.
        #[inline(never)]
        fn compute_derivatives / compute_derivatives_avx => compute_derivatives_baseline
            (&mut self, notice: &mut Option<String>) -> Result<(), String>
    }

    #[inline(always)]
    fn compute_derivatives_baseline(&mut self, notice: &mut Option<String>) -> Result<(), String> {
        if self.dirty && self.evaluate_with_derivatives(notice) {
            return Ok(());
        }
        // Also where that failed: the evaluation alone names why.
        *notice = self.update()?;
        if !self.reachable {
            return Err("the inputs have no valid solution, so there are no derivatives".into());
        }
        if !self.derivatives_known {
            self.zeros_where_extrapolated();
            let a = Arguments::of(&self.values, self.inputs_time);
            let out = &mut *self.buffer;
            if let Err(e) = psu6_equations::evaluate_derivatives(&a.q, &a.q_dot, a.q_ddot, a.load, a.platform, out) {
                return Err(describe(&e));
            }
            self.keep_derivatives();
        }
        Ok(())
    }

    /// New inputs' outputs and derivatives from one evaluation (`evaluate_derivatives` gives
    /// `evaluate`'s bits too): an importer's Jacobian right after setting the inputs evaluates
    /// once, not twice. False, with nothing changed, where it fails.
    #[inline(always)]
    fn evaluate_with_derivatives(&mut self, notice: &mut Option<String>) -> bool {
        if check_inputs(&TABLE, &self.values).is_err() {
            return false;
        }
        self.zeros_where_extrapolated();
        let a = Arguments::of(&self.values, self.inputs_time);
        let out = &mut *self.buffer;
        if psu6_equations::evaluate_derivatives_unchecked(&a.q, &a.q_dot, a.q_ddot, a.load, a.platform, out).is_err() {
            return false;
        }
        // Without the inverse: its copy would cost every Jacobian, and the derivatives give κ.
        match self.accept(None, None) {
            Ok(stroke) => *notice = stroke,
            Err(_) => return false,
        }
        self.dirty = false;
        self.keep_derivatives();
        true
    }

    /// `buffer`'s motion back to zeros if an extrapolation wrote it: `evaluate_derivatives`
    /// leaves its structural zeros alone (for the wind-tunnel rig, 333 stores a call saved), so
    /// they must be there.
    #[inline(always)]
    fn zeros_where_extrapolated(&mut self) {
        if std::mem::take(&mut *self.motion_extrapolated) {
            self.buffer.motion = [[0.0; 18]; 24];
        }
    }

    /// κ's gradient to the buffer `evaluate_derivatives` wrote, and both through the
    /// extrapolation, `lead` seconds after the inputs were set: with q + q̇·τ + ½q̈·τ² and
    /// q̇ + q̈·τ the rate and acceleration inputs also act through the pose and rate. In place,
    /// with no table: a column is read from them. And `jacobian_condition` from their certified
    /// one if a read has not computed it yet: the same bits, without computing it again.
    #[inline(always)]
    fn keep_derivatives(&mut self) {
        let lead = self.time() - self.inputs_time;
        let (certified, gradient) = condition_gradient(&self.buffer);
        // κ reads the pose only.
        *self.condition_gradient = std::array::from_fn(|u| if u < 6 { gradient[u] } else { 0.0 });
        // Tested once here, not in each of the eight calls (out of line) an importer's Jacobian
        // right after setting the inputs, at lead 0, would make.
        if lead != 0.0 {
            *self.motion_extrapolated = true;
            let d = &mut *self.buffer;
            super::through_extrapolation(&mut d.motion, lead);
            for row in d.force_derivatives.iter_mut().chain([&mut *self.condition_gradient]) {
                super::row_through_extrapolation(row, lead);
            }
        }
        *self.table = None;
        self.derivatives_known = true;
        if let (false, Some(condition)) = (self.condition_known, certified) {
            self.values[rigid::JACOBIAN_CONDITION] = condition;
            self.condition_known = true;
        }
    }

    /// Checks the parameters before leaving initialization.
    pub fn check_parameters(&self) -> Result<(), String> {
        let largest = self.values[rigid::MAX_JACOBIAN_CONDITION];
        if !(largest >= 1.0 && largest.is_finite()) {
            return Err(format!("max_jacobian_condition: must be finite and at least 1, found {largest}"));
        }
        check_platform(&TABLE.read(&self.values, Key::Platform))
    }

    #[inline]
    pub fn get_real(&mut self, vr: u32) -> Result<f64, AccessError> {
        real_signal(&Self::ACCESS, vr)?;
        if vr as usize == rigid::JACOBIAN_CONDITION {
            self.condition_up_to_date();
        }
        Ok(self.values[vr as usize])
    }

    /// Real signals `run`, if they all are Real, as `get_real` reads each.
    #[inline]
    pub fn real_run(&mut self, run: std::ops::Range<usize>) -> Option<&[f64]> {
        if !super::all_real(&REALS_BEFORE, &run) {
            return None;
        }
        if run.contains(&rigid::JACOBIAN_CONDITION) {
            self.condition_up_to_date();
        }
        Some(&self.values[run])
    }

    /// `jacobian_condition` computed, if it is not yet, for a read.
    #[inline]
    fn condition_up_to_date(&mut self) {
        if !self.condition_known {
            self.values[rigid::JACOBIAN_CONDITION] = self.condition_of_the_jacobian();
            self.condition_known = true;
        }
        self.inverse.wanted = true;
    }

    /// The condition number of the last valid evaluation's Jacobian, from its J⁻ᵀ if it has one.
    fn condition_of_the_jacobian(&self) -> f64 {
        condition_number(&self.jacobian, self.inverse.of_the_jacobian.as_ref())
    }

    #[inline]
    pub fn set_reals(&mut self, refs: &[u32], values: &[f64], settable: Settable) -> Result<(), (u32, AccessError)> {
        self.dirty |= !refs.is_empty();
        self.derivatives_known &= refs.is_empty();
        let time = self.time();
        super::write_reals(
            (&mut self.values, &Self::ACCESS, rigid::INPUTS),
            (refs, values),
            settable,
            (&mut self.inputs_time, time),
        )
    }

    pub fn get_boolean(&self, vr: u32) -> Result<bool, AccessError> {
        boolean(&Self::ACCESS, vr, self.reachable, self.outside_stroke)
    }

    /// Bytes of the whole model, for serialized FMU states.
    pub fn serialize(&self) -> Vec<u8> {
        let mut bytes = state_header(Self::MAGIC, Self::SERIALIZED_SIZE);
        let mut values = self.values;
        if !self.condition_known {
            values[rigid::JACOBIAN_CONDITION] = self.condition_of_the_jacobian();
        }
        for v in values.iter().chain([&self.inputs_time]) {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        bytes.extend([self.reachable, self.dirty].map(u8::from));
        bytes.extend(self.outside_stroke.flags().map(u8::from));
        bytes
    }

    /// The model of serialized bytes, checked: this FMU's format and rig, finite numbers (inputs
    /// may be anything `SetReal` accepts), flags that are flags. The outputs are evaluated again
    /// before they are read, so a state cannot claim results its inputs do not give.
    pub fn from_bytes(bytes: &[u8]) -> Result<RigidModel, String> {
        let body = state_body(bytes, Self::MAGIC, Self::SERIALIZED_SIZE)?;
        let (values, rest) = read_numbers::<{ rigid::SIGNALS }>(&TABLE, body, (0, ""))?;
        let ([inputs_time], flags) = read_numbers::<1>(&TABLE, rest, (rigid::SIGNALS, "the inputs' time"))?;
        let [reachable, _, a, b, c, d, e, f] = read_flags::<8>(flags)?;
        // The Jacobian and derivatives are not stored: `dirty` has the outputs evaluated again
        // before a read.
        let outside_stroke = OutsideStroke::from_flags([a, b, c, d, e, f]);
        Ok(RigidModel { values, reachable, dirty: true, outside_stroke, inputs_time, ..RigidModel::default() })
    }

    /// Each signal's role and type by value reference.
    pub const ACCESS: [Access; rigid::SIGNALS] = TABLE.access();

    pub const MAGIC: &'static [u8] = b"psu6-fmu-state-5";
    /// Magic, rig fingerprint, values, inputs' time, flags (reachable, dirty, six outside-stroke).
    pub const SERIALIZED_SIZE: usize = 16 + 16 + 8 * rigid::SIGNALS + 8 + 2 + 6;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Settable;
    use psu6_model::sample::{random_motion, SplitMix64};

    /// The rig the library was built for.
    fn rig() -> psu6_model::Rig {
        std::env::var_os("PSU6_GEOMETRY")
            .map_or_else(psu6_model::Rig::wind_tunnel, |p| psu6_model::Rig::from_file(p).unwrap())
    }

    fn at(motion: &psu6_model::Motion, largest: Option<f64>) -> RigidModel {
        let mut model = RigidModel::default();
        set_motion(&mut model, motion);
        if let Some(largest) = largest {
            model.values[rigid::MAX_JACOBIAN_CONDITION] = largest;
        }
        model
    }

    /// Sets the model's 24 inputs to `motion` without load.
    fn set_motion(model: &mut RigidModel, motion: &psu6_model::Motion) {
        let inputs = rigid::inputs(motion, &psu6_model::Wrench::default());
        let refs: Vec<u32> = rigid::INPUTS.map(|vr| vr as u32).collect();
        model.set_reals(&refs, &inputs, Settable::InputsAndParameters).unwrap();
    }

    /// A derivative call that evaluates gives the evaluation's stroke notice, once: the step or
    /// read after it finds the outputs up to date and has nothing to report.
    #[test]
    fn a_derivative_that_evaluates_gives_the_stroke_notice() {
        let mut model = RigidModel::default();
        model.update().unwrap();
        let pitch = TABLE.range(Key::Pose).start as u32 + 4;
        let condition = [rigid::JACOBIAN_CONDITION as u32];
        for (value, expected) in [(0.52, Some("slider 2 is 0.036254 m outside its stroke")), (0.521, None), (0.0, None)]
        {
            model.set_reals(&[pitch], &[value], Settable::Inputs).unwrap();
            let mut notice = None;
            model.derivative((&condition, &[pitch]), (&[1.0], &mut [0.0]), false, &mut notice).unwrap();
            match expected {
                Some(text) => assert!(notice.as_deref().is_some_and(|n| n.contains(text)), "{notice:?}"),
                None => assert_eq!(notice, None, "pitch {value}: the same excursion, or none"),
            }
            assert_eq!(model.update().unwrap(), None, "reported once");
        }
    }

    /// Read, or serialized and restored unread, the output is nalgebra's SVD condition number.
    #[test]
    fn jacobian_condition_is_the_exact_one_when_read_or_serialized() {
        let rig = rig();
        let mut rng = SplitMix64::new(5);
        for _ in 0..200 {
            let motion = random_motion(&rig, &mut rng);
            let expected = psu6_model::kinematics::condition_number(&rig.jacobian(&motion.q).unwrap());
            let mut model = at(&motion, None);
            model.update().unwrap();
            assert!(!model.condition_known, "the bound clears the pose, nothing computed yet");
            let mut restored = RigidModel::from_bytes(&model.serialize()).unwrap();
            for read in
                [model.get_real(rigid::JACOBIAN_CONDITION as u32), restored.get_real(rigid::JACOBIAN_CONDITION as u32)]
            {
                let read = read.unwrap();
                assert!((read / expected - 1.0).abs() < 1e-13, "{read} against {expected}");
            }
        }
    }

    /// Read after each evaluation, κ comes from the inverse that the next evaluation's solve
    /// formed: the bits of one computed alone. Unread, the next evaluation forms none.
    #[test]
    fn a_condition_read_each_step_has_the_bits_of_one_computed_alone() {
        let rig = rig();
        let mut rng = SplitMix64::new(13);
        let mut reading = RigidModel::default();
        let step = |model: &mut RigidModel, motion: &psu6_model::Motion| {
            set_motion(model, motion);
            model.update().unwrap();
        };
        for k in 0..200 {
            let motion = random_motion(&rig, &mut rng);
            step(&mut reading, &motion);
            assert_eq!(reading.inverse.of_the_jacobian.is_some(), k > 0, "step {k}: formed after a read");
            let read = reading.get_real(rigid::JACOBIAN_CONDITION as u32).unwrap();
            let mut alone = at(&motion, None);
            alone.update().unwrap();
            assert!(alone.inverse.of_the_jacobian.is_none());
            let expected = alone.get_real(rigid::JACOBIAN_CONDITION as u32).unwrap();
            assert_eq!(read.to_bits(), expected.to_bits(), "step {k}: {read} against {expected}");
        }
        let motion = random_motion(&rig, &mut rng);
        step(&mut reading, &motion);
        step(&mut reading, &motion);
        assert!(reading.inverse.of_the_jacobian.is_none(), "κ unread since the evaluation before");
    }

    /// Where the bound cannot clear the pose, the exact number decides.
    #[test]
    fn the_exact_condition_number_decides_near_the_limit() {
        let home = psu6_model::Motion::default();
        let kappa = psu6_model::kinematics::condition_number(&rig().jacobian(&home.q).unwrap());
        let mut above = at(&home, Some(kappa * 1.001));
        above.update().unwrap();
        assert!(above.condition_known && above.reachable());
        assert!((above.values[rigid::JACOBIAN_CONDITION] / kappa - 1.0).abs() < 1e-13);
        let mut below = at(&home, Some(kappa * 0.999));
        let message = below.update().unwrap_err();
        assert!(message.contains("exceeds max_jacobian_condition") && !below.reachable(), "{message}");
    }

    /// Before initialization ends a platform value may be anything: the evaluation, which checks
    /// only the inputs, still names it, and tells it from inputs that overflow the results.
    #[test]
    fn a_non_finite_platform_value_or_an_overflow_is_named() {
        let mass = rigid::PLATFORM_PARAMETERS.start as u32;
        let mut model = at(&psu6_model::Motion::default(), None);
        model.set_reals(&[mass], &[f64::NAN], Settable::InputsAndParameters).unwrap();
        let message = model.update().unwrap_err();
        assert!(message.contains("platform_mass is not finite"), "{message}");
        let mut model = at(&psu6_model::Motion::default(), None);
        let moment = rigid::TABLE.range(Key::Load).end as u32 - 1;
        model.set_reals(&[moment], &[1.7e308], Settable::Inputs).unwrap();
        let message = model.update().unwrap_err();
        assert!(message.contains("overflowed"), "{message}");
    }

    /// The 25 Real outputs at the model's current inputs and time.
    fn outputs(model: &mut RigidModel) -> Vec<f64> {
        model.update().unwrap();
        let refs: Vec<u32> = (0..24).map(|k| (rigid::TABLE.range(Key::SliderPosition).start + k) as u32).collect();
        let mut values: Vec<f64> = refs.iter().map(|&vr| model.get_real(vr).unwrap()).collect();
        values.push(model.get_real(rigid::JACOBIAN_CONDITION as u32).unwrap());
        values
    }

    /// Directional derivatives against central differences of the outputs, also `lead` after the
    /// inputs were set (the motion extrapolated); the adjoint is the transpose.
    #[test]
    fn derivatives_are_central_differences_of_the_outputs_and_the_adjoint_their_transpose() {
        let rig = rig();
        let mut rng = SplitMix64::new(9);
        let unknowns: Vec<u32> = (0..24)
            .map(|k| (rigid::TABLE.range(Key::SliderPosition).start + k) as u32)
            .chain([rigid::JACOBIAN_CONDITION as u32])
            .collect();
        let knowns: Vec<u32> = rigid::INPUTS.map(|vr| vr as u32).collect();
        let mut worst = 0.0f64;
        for (case, lead) in [0.0, 0.0, 0.0, 2e-3, 5e-3].into_iter().enumerate() {
            let motion = random_motion(&rig, &mut rng);
            let load = psu6_model::sample::random_load(&mut rng, 500.0, 100.0);
            let inputs = rigid::inputs(&motion, &load);
            let mut model = at(&motion, None);
            model.set_reals(&knowns, &inputs, Settable::Inputs).unwrap();
            model.step_to(lead);
            let mut jacobian = vec![[0.0; 24]; 25];
            for (u, &known) in knowns.iter().enumerate() {
                let mut column = vec![0.0; 25];
                model.derivative((&unknowns, &[known]), (&[1.0], &mut column), false, &mut None).unwrap();
                for (row, v) in jacobian.iter_mut().zip(column) {
                    row[u] = v;
                }
                // Central differences: the inputs set at t = 0, read at `lead`.
                let h = 1e-6 * inputs[u].abs().max(if u >= 18 { 100.0 } else { 1.0 });
                let at_offset = |delta: f64| {
                    let mut moved = inputs;
                    moved[u] += delta;
                    let mut m = RigidModel::default();
                    m.set_reals(&knowns, &moved, Settable::InputsAndParameters).unwrap();
                    m.step_to(lead);
                    outputs(&mut m)
                };
                let (plus, minus) = (at_offset(h), at_offset(-h));
                for (o, row) in jacobian.iter().enumerate() {
                    let central = (plus[o] - minus[o]) / (2.0 * h);
                    let scale = row.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
                    worst = worst.max((row[u] - central).abs() / scale);
                }
            }
            // The adjoint with unit seeds per unknown gives the rows.
            for (o, &unknown) in unknowns.iter().enumerate() {
                let mut row = vec![0.0; 24];
                model.derivative((&[unknown], &knowns), (&[1.0], &mut row), true, &mut None).unwrap();
                for (u, v) in row.iter().enumerate() {
                    assert!((v - jacobian[o][u]).abs() <= 1e-12 * jacobian[o][u].abs().max(1e-300), "case {case}");
                }
            }
        }
        eprintln!("worst |∂ − central difference| {worst:.2e} of each output's largest derivative");
        assert!(worst < 1e-6, "{worst:e}");
    }

    /// Derivatives asked for right after new inputs evaluate once for both (the fused path); the
    /// outputs (`jacobian_condition` too, which the derivatives give) and derivatives are those
    /// of a read first, to the bit, also `lead` after the inputs were set.
    #[test]
    fn derivatives_before_a_read_give_the_bits_of_a_read_first() {
        let rig = rig();
        let mut rng = SplitMix64::new(21);
        let unknowns: Vec<u32> = (0..24).map(|k| (rigid::TABLE.range(Key::SliderPosition).start + k) as u32).collect();
        let knowns: Vec<u32> = rigid::INPUTS.map(|vr| vr as u32).collect();
        let seed: Vec<f64> = (0..24).map(|k| 1.0 + 0.1 * k as f64).collect();
        for lead in [0.0, 0.0, 3e-3] {
            let motion = random_motion(&rig, &mut rng);
            let load = psu6_model::sample::random_load(&mut rng, 500.0, 100.0);
            let inputs = rigid::inputs(&motion, &load);
            let [mut fused, mut read_first] = [(); 2].map(|_| {
                let mut model = at(&motion, None);
                model.set_reals(&knowns, &inputs, Settable::Inputs).unwrap();
                model.step_to(lead);
                model
            });
            // Read with jacobian_condition before the derivatives, which then compute it alone.
            let read = outputs(&mut read_first);
            let sensitivities = [&mut fused, &mut read_first].map(|model| {
                let mut sensitivity = vec![0.0; 24];
                model.derivative((&unknowns, &knowns), (&seed, &mut sensitivity), false, &mut None).unwrap();
                sensitivity
            });
            assert!(fused.up_to_date());
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&sensitivities[0]), bits(&sensitivities[1]));
            assert!(sensitivities[0].iter().any(|&v| v != 0.0));
            assert!(fused.condition_known, "the derivatives gave jacobian_condition");
            assert_eq!(bits(&outputs(&mut fused)), bits(&read));
        }
    }

    /// The unknowns' remembered rows give the derivatives a list too long to remember gives, and
    /// a list that differs from the remembered one only in one reference is checked again.
    #[test]
    fn remembered_unknowns_in_any_order_give_the_same_derivatives_and_a_changed_list_is_checked() {
        let mut rng = SplitMix64::new(3);
        let mut model = at(&random_motion(&rig(), &mut rng), None);
        let outputs: Vec<u32> = (0..24)
            .map(|k| (rigid::TABLE.range(Key::SliderPosition).start + k) as u32)
            .chain([rigid::JACOBIAN_CONDITION as u32])
            .collect();
        let repeated: Vec<u32> = outputs.iter().cycle().take(3 * outputs.len()).copied().collect();
        assert!(repeated.len() > super::super::ROWS_REMEMBERED);
        for known in rigid::INPUTS.map(|vr| vr as u32) {
            let (mut short, mut long) = (vec![0.0; outputs.len()], vec![0.0; repeated.len()]);
            model.derivative((&outputs, &[known]), (&[1.0], &mut short), false, &mut None).unwrap();
            model.derivative((&repeated, &[known]), (&[1.0], &mut long), false, &mut None).unwrap();
            model.derivative((&outputs, &[known]), (&[1.0], &mut short), false, &mut None).unwrap();
            assert!(short.iter().any(|d| *d != 0.0));
            for chunk in long.chunks(outputs.len()) {
                assert_eq!(
                    chunk.iter().map(|d| d.to_bits()).collect::<Vec<_>>(),
                    short.iter().map(|d| d.to_bits()).collect::<Vec<_>>()
                );
            }
            // Remembered rows that do not follow each other (the outputs' own do).
            let reversed: Vec<u32> = outputs.iter().rev().copied().collect();
            let mut backwards = vec![0.0; reversed.len()];
            model.derivative((&reversed, &[known]), (&[1.0], &mut backwards), false, &mut None).unwrap();
            model.derivative((&reversed, &[known]), (&[1.0], &mut backwards), false, &mut None).unwrap();
            backwards.reverse();
            assert_eq!(
                backwards.iter().map(|d| d.to_bits()).collect::<Vec<_>>(),
                short.iter().map(|d| d.to_bits()).collect::<Vec<_>>()
            );
        }
        let mut changed = outputs.clone();
        changed[7] = rigid::TABLE.range(Key::Load).start as u32;
        let mut out = vec![7.0; changed.len()];
        let error = model.derivative((&changed, &[0]), (&[1.0], &mut out), false, &mut None).unwrap_err();
        assert!(error.contains("`load_Fx` is not a Real output"), "{error}");
        assert!(out.iter().all(|&v| v == 7.0), "an error leaves the sensitivities alone");
    }

    /// A column of every output is read only while the derivatives are those of the current
    /// inputs and time: model exchange's time set (the motion then extrapolated further), new
    /// inputs, or inputs with no solution make them stale, and the column's call computes
    /// them again (or fails), giving what a model that never computed them gives.
    #[test]
    fn a_current_column_is_never_one_of_a_time_or_inputs_since_replaced() {
        let mut rng = SplitMix64::new(11);
        let (first, second) = (random_motion(&rig(), &mut rng), random_motion(&rig(), &mut rng));
        let known = rigid::INPUTS.start as u32 + 4;
        let column = |model: &mut RigidModel, known: u32| {
            let mut out = vec![0.0; 25];
            model.derivative((&EVERY_OUTPUT, &[known]), (&[1.0], &mut out), false, &mut None).map(|()| out)
        };
        // Every input's column, as bits.
        let columns = |model: &mut RigidModel| -> Vec<u64> {
            rigid::INPUTS.flat_map(|known| column(model, known as u32).unwrap()).map(f64::to_bits).collect()
        };
        // A model that never computed derivatives: the inputs set at `set`, read at `time`.
        let fresh = |motion: &psu6_model::Motion, (set, time): (f64, f64)| {
            let mut model = RigidModel::default();
            model.set_time(set);
            set_motion(&mut model, motion);
            model.set_time(time);
            columns(&mut model)
        };
        let mut model = at(&first, None);
        column(&mut model, known).unwrap();
        assert!(model.current_column(&EVERY_OUTPUT, known).is_some());
        model.set_time(0.01);
        assert!(model.current_column(&EVERY_OUTPUT, known).is_none(), "the time moved on");
        assert_eq!(columns(&mut model), fresh(&first, (0.0, 0.01)));
        // The extrapolation wrote where the derivatives are zero for every input (∂s/∂q̇):
        // new inputs' columns must not keep that.
        set_motion(&mut model, &second);
        assert!(model.current_column(&EVERY_OUTPUT, known).is_none(), "new inputs");
        assert_eq!(columns(&mut model), fresh(&second, (0.01, 0.01)));
        let mut far = second;
        far.q[2] = 10.0;
        set_motion(&mut model, &far);
        assert!(column(&mut model, known).is_err() && model.current_column(&EVERY_OUTPUT, known).is_none());
    }

    /// A run of consecutive references reads and writes as each reference would on its own,
    /// the condition number computed when the run holds it; a run that holds a Boolean, or
    /// writes past the inputs, is refused as one reference at a time would be.
    #[test]
    fn runs_of_references_read_and_write_as_each_one_alone() {
        let mut rng = SplitMix64::new(4);
        let inputs: Vec<u32> = rigid::INPUTS.map(|vr| vr as u32).collect();
        let values = rigid::inputs(&random_motion(&rig(), &mut rng), &psu6_model::Wrench::default());
        let mut by_run = crate::model::Model::Rigid(RigidModel::default());
        let mut one_by_one = RigidModel::default();
        by_run.set_reals(&inputs, &values, Settable::Inputs).unwrap();
        for (&vr, &value) in inputs.iter().zip(&values) {
            one_by_one.set_reals(&[vr], &[value], Settable::Inputs).unwrap();
        }
        by_run.update().unwrap();
        one_by_one.update().unwrap();
        let outputs: Vec<u32> = (rigid::TABLE.range(Key::SliderPosition).start as u32
            ..=rigid::JACOBIAN_CONDITION as u32)
            .filter(|&vr| rigid::TABLE.signal(vr as usize).is_some_and(|s| s.kind == psu6_model::signals::Kind::Real))
            .collect();
        assert!(outputs.windows(2).all(|w| w[1] == w[0] + 1), "a run: {outputs:?}");
        let mut read = vec![0.0; outputs.len()];
        by_run.get_reals(&outputs, &mut read).unwrap();
        let each: Vec<f64> = outputs.iter().map(|&vr| one_by_one.get_real(vr).unwrap()).collect();
        assert_eq!(
            read.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            each.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
        assert!(read.last().is_some_and(|condition| *condition >= 1.0), "the condition number is computed");
        let with_boolean = [rigid::REACHABLE as u32 - 1, rigid::REACHABLE as u32];
        assert_eq!(
            by_run.get_reals(&with_boolean, &mut [0.0; 2]),
            Err(AccessError::WrongType(rigid::REACHABLE as u32))
        );
        let past_inputs = [rigid::INPUTS.end as u32 - 1, rigid::INPUTS.end as u32];
        assert!(by_run.set_reals(&past_inputs, &[0.0; 2], Settable::Inputs).is_err());
    }

    #[test]
    fn derivatives_name_what_they_cannot_give() {
        let mut model = at(&psu6_model::Motion::default(), None);
        let load = rigid::TABLE.range(Key::Load).start as u32;
        let error = model.derivative((&[load], &[0]), (&[1.0], &mut [0.0]), false, &mut None).unwrap_err();
        assert!(error.contains("`load_Fx` is not a Real output"), "{error}");
        let mass = rigid::PLATFORM_PARAMETERS.start as u32;
        let f1 = rigid::TABLE.range(Key::SliderForce).start as u32;
        let error = model.derivative((&[f1], &[mass]), (&[1.0], &mut [0.0]), false, &mut None).unwrap_err();
        assert!(error.contains("`platform_mass` is not an input"), "{error}");
    }

    /// The SVD fallback gives what the kernel's certified method gives, σ² included (the
    /// gradient divides by them), on the rig's Jacobians at random poses.
    #[test]
    fn the_svd_fallback_gives_the_kernels_singular_values_and_vectors() {
        let rig = rig();
        let mut rng = SplitMix64::new(5);
        for _ in 0..200 {
            let motion = random_motion(&rig, &mut rng);
            let jacobian = psu6_equations::jacobian(&motion.q.into()).unwrap();
            let kernel = condition::condition_number_with_vectors(&jacobian).unwrap();
            let svd = condition_with_vectors_by_svd(&jacobian);
            assert!((svd.condition / kernel.condition - 1.0).abs() < 1e-12, "κ");
            for (a, b) in [(svd.largest, kernel.largest), (svd.smallest, kernel.smallest)] {
                assert!((a.0 / b.0 - 1.0).abs() < 1e-12, "σ²: {} against {}", a.0, b.0);
                let sign = (0..6).map(|k| a.1[k] * b.1[k]).sum::<f64>().signum();
                assert!((0..6).all(|k| (a.1[k] - sign * b.1[k]).abs() < 1e-10), "{:?} against {:?}", a.1, b.1);
            }
        }
    }
}
