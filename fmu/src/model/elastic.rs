//! The elastic-strut model: the inputs are the commanded motion, the sliders follow its rigid
//! inverse kinematics, and the platform's actual pose and rate are the continuous states.
//! Model exchange reads the derivatives; co-simulation integrates them over each step with the
//! commanded motion extrapolated from the step's start (Verner's Runge–Kutta 6(5) pair).

use nalgebra::{Matrix6, Vector6};
use psu6_equations::{ElasticSolution, SliderMotion};
use psu6_model::signals::elastic::{self, TABLE};
use psu6_model::signals::{all_finite_arrays, Access, Key};

use super::integrator::{self, Stop};
use super::{
    avx_dispatched_method, boolean, check_inputs, check_platform, describe, extrapolated, read_flags, read_numbers,
    real_signal, state_body, state_header, track_stroke, AccessError, OutsideStroke, Settable,
};

/// The outputs written at each evaluation, in table order.
const OUTPUTS: [Key; 5] =
    [Key::SliderPosition, Key::SliderForce, Key::PoseError, Key::StrutTension, Key::ActualPoseAcceleration];

use crate::facts::DEFAULT_INTEGRATOR_TOLERANCE as DEFAULT_TOLERANCE;

/// The whole state of one instance's elastic model (copied for FMU states).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ElasticModel {
    /// Every Real signal by index: time, inputs, outputs, states, parameters.
    values: [f64; elastic::SIGNALS],
    reachable: bool,
    outside_stroke: OutsideStroke,
    /// Inputs, states or parameters changed since the last evaluation.
    dirty: bool,
    /// The natural frequencies are those of the current state (computed when read).
    frequencies_current: bool,
    /// The mass matrix of the last valid evaluation, for the natural frequencies (not part of
    /// a serialized state: a deserialized one is evaluated again before it is read).
    mass_matrix: [[f64; 6]; 6],
    /// Initialization is over: the states are the model's own (before, they follow the
    /// quasi-static start of the inputs).
    started: bool,
    /// When the inputs were last set, as in the rigid model.
    inputs_time: f64,
    /// The integrator's next step size (s).
    step_size: f64,
    /// ∂(unknowns)/∂(states, inputs) at the last valid evaluation, once asked for.
    derivatives: ElasticOutputDerivatives,
    derivatives_known: bool,
    rows_of: super::Cache<super::RowsOf>,
    /// The evaluation the integrator's last stage made at the end of the last co-simulation
    /// step, which is the outputs' evaluation there: `update` takes it unless something it was
    /// made from has changed since (every change goes through `changed`, which drops it).
    last_stage: Option<LastStage>,
}

/// An evaluation of the model at its current time, inputs, parameters and states.
#[derive(Clone, Copy, Debug, PartialEq)]
struct LastStage {
    sliders: SliderMotion,
    solution: ElasticSolution,
}

impl Default for ElasticModel {
    fn default() -> Self {
        let mut values = [0.0; elastic::SIGNALS];
        TABLE.write(&mut values, Key::Platform, &psu6_equations::PLATFORM_DEFAULT);
        TABLE.write(&mut values, Key::Spring, &psu6_equations::SPRING_DEFAULT.unwrap_or([0.0; 2]));
        values[elastic::INTEGRATOR_TOLERANCE] = DEFAULT_TOLERANCE;
        ElasticModel {
            values,
            reachable: false,
            outside_stroke: OutsideStroke::default(),
            dirty: true,
            frequencies_current: false,
            mass_matrix: [[0.0; 6]; 6],
            started: false,
            inputs_time: 0.0,
            step_size: 0.0,
            derivatives: ElasticOutputDerivatives([[0.0; ROWS_USED]; COLUMNS]),
            derivatives_known: false,
            rows_of: super::Cache::default(),
            last_stage: None,
        }
    }
}

/// What an error of the generated elastic equations tells the user.
#[cold]
fn model_error(error: psu6_equations::PoseError) -> String {
    format!("the elastic model: {}", describe(&error))
}

/// What an error of the commanded motion's sliders tells the user.
#[cold]
fn command_error(error: psu6_equations::PoseError) -> String {
    format!("the commanded pose: {}", describe(&error))
}

/// The commanded motion at a time: pose, rate, acceleration.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Command {
    q: [f64; 6],
    q_dot: [f64; 6],
    q_ddot: [f64; 6],
}

impl Command {
    #[inline(always)]
    fn ahead(&self, tau: f64) -> Command {
        let (q, q_dot) = extrapolated(&self.q, &self.q_dot, &self.q_ddot, tau);
        Command { q, q_dot, q_ddot: self.q_ddot }
    }

    #[inline(always)]
    fn sliders(&self) -> Result<SliderMotion, String> {
        psu6_equations::slider_motion(&self.q, &self.q_dot, &self.q_ddot).map_err(command_error)
    }
}

const REALS_BEFORE: [u16; elastic::SIGNALS + 1] = super::reals_before(&ElasticModel::ACCESS);

/// Columns of [`ElasticOutputDerivatives`]: the 12 states, then the 24 inputs.
const COLUMNS: usize = 36;
/// Rows: q̈ (6), F (6), N (6), L (6), pose error (6), natural frequencies (6), q̇ (6), q (6).
const ROWS_USED: usize = 48;
const ROW_GROUPS: [Key; 8] = [
    Key::ActualPoseAcceleration,
    Key::SliderForce,
    Key::StrutTension,
    Key::SliderPosition,
    Key::PoseError,
    Key::NaturalFrequency,
    Key::ActualPoseRate,
    Key::ActualPose,
];

/// Per value reference, its row (unknowns) or column (knowns) in [`ElasticOutputDerivatives`].
const DERIVATIVE_ROWS: super::Places<{ elastic::SIGNALS + 1 }> = super::Places::new({
    let mut rows = [super::NONE; elastic::SIGNALS];
    let mut g = 0;
    while g < ROW_GROUPS.len() {
        let range = TABLE.range(ROW_GROUPS[g]);
        let mut k = 0;
        while k < 6 {
            rows[range.start + k] = (6 * g + k) as u8;
            k += 1;
        }
        g += 1;
    }
    rows
});
const DERIVATIVE_COLUMNS: super::Places<{ elastic::SIGNALS + 1 }> = super::Places::new({
    let mut columns = [super::NONE; elastic::SIGNALS];
    let mut k = 0;
    while k < 12 {
        columns[elastic::STATES.start + k] = k as u8;
        k += 1;
    }
    let mut k = 0;
    while k < 24 {
        columns[elastic::INPUTS.start + k] = (12 + k) as u8;
        k += 1;
    }
    columns
});

/// ∂(q̈, F, N, L, pose error, natural frequencies, q̇, q)/∂(states, inputs) of the elastic FMU,
/// by column (state or input), as the rigid model's.
#[derive(Clone, Copy, Debug, PartialEq)]
struct ElasticOutputDerivatives([[f64; ROWS_USED]; COLUMNS]);

impl ElasticOutputDerivatives {
    /// From the elastic equations' derivatives (knowns q, q̇, s, ṡ, s̈, load) and the rigid
    /// slider motion's (of the commanded motion, `lead` after the inputs were set).
    fn fill(
        &mut self,
        elastic: &psu6_equations::ElasticDerivatives,
        rigid: &psu6_equations::Derivatives,
        stiffness: f64,
        lead: f64,
    ) {
        // Row by row, each output's derivatives along the elastic knowns carried to the states
        // and the inputs; then stored by column.
        let mut rows = [[0.0; COLUMNS]; ROWS_USED];
        let compose = |partial: &[f64; 36]| -> [f64; COLUMNS] {
            let mut row = [0.0; COLUMNS];
            row[..12].copy_from_slice(&partial[..12]);
            for m in 0..18 {
                let p = partial[12 + m];
                if p != 0.0 {
                    for u in 0..24 {
                        row[12 + u] += p * rigid.motion[u][m];
                    }
                }
            }
            for k in 0..6 {
                row[30 + k] += partial[30 + k];
            }
            row
        };
        for i in 0..6 {
            rows[i] = compose(&elastic.q_ddot[i]);
            rows[6 + i] = compose(&elastic.forces[i]);
            rows[12 + i] = compose(&elastic.tensions[i]);
            // L: the rigid slider positions of the commanded pose.
            for u in 0..24 {
                rows[18 + i][12 + u] = rigid.motion[u][i];
            }
            // actual − commanded.
            rows[24 + i][i] = 1.0;
            rows[24 + i][12 + i] = -1.0;
        }
        for (i, row) in frequency_derivatives(elastic, stiffness).iter().enumerate() {
            rows[30 + i] = compose(row);
        }
        for k in 0..6 {
            rows[36 + k][6 + k] = 1.0;
            rows[42 + k][k] = 1.0;
        }
        for (c, column) in self.0.iter_mut().enumerate() {
            *column = std::array::from_fn(|r| rows[r][c]);
        }
        super::through_extrapolation(&mut self.0[12..], lead);
    }
}

/// ∂f_i over the elastic knowns of the natural frequencies f = √λ/2π, K·v = λ·M·v with
/// K = k·GᵀG (G's rows the strut length gradients): dλ = vᵀ·(dK − λ·dM)·v for an M-normalized v
/// (where the eigenvalue is simple).
#[allow(clippy::needless_range_loop)] // columns of several tables by one index
fn frequency_derivatives(d: &psu6_equations::ElasticDerivatives, stiffness: f64) -> [[f64; 36]; 6] {
    let mass = Matrix6::from_fn(|i, j| d.mass_matrix[i][j]);
    let g = Matrix6::from_fn(|i, j| d.length_gradients[i][j]);
    let stiffness_matrix = stiffness * g.transpose() * g;
    let mut out = [[0.0; 36]; 6];
    let Some(cholesky) = (0.5 * (mass + mass.transpose())).cholesky() else { return out };
    let Some(l_inv) = cholesky.l().try_inverse() else { return out };
    let reduced = l_inv * stiffness_matrix * l_inv.transpose();
    let eigen = nalgebra::SymmetricEigen::new(0.5 * (reduced + reduced.transpose()));
    let mut order: [usize; 6] = std::array::from_fn(|k| k);
    order.sort_unstable_by(|&a, &b| eigen.eigenvalues[a].total_cmp(&eigen.eigenvalues[b]));
    for (rank, &e) in order.iter().enumerate() {
        let lambda = eigen.eigenvalues[e].max(0.0);
        let frequency = lambda.sqrt() / (2.0 * std::f64::consts::PI);
        if frequency <= 0.0 {
            continue;
        }
        let v = l_inv.transpose() * eigen.eigenvectors.column(e);
        let gv = g * v;
        for c in 0..36 {
            let dg = Matrix6::from_fn(|i, k| d.length_gradient_partials[6 * i + k][c]);
            // vᵀ·dK·v = 2k·(G·v)ᵀ·(dG·v).
            let dk = 2.0 * stiffness * gv.dot(&(dg * v));
            let mut dm = Matrix6::zeros();
            let mut k = 0;
            for r in 0..6 {
                for s in r..6 {
                    dm[(r, s)] = d.mass_matrix_partials[k][c];
                    dm[(s, r)] = d.mass_matrix_partials[k][c];
                    k += 1;
                }
            }
            let d_lambda = dk - lambda * v.dot(&(dm * v));
            out[rank][c] = d_lambda / (8.0 * std::f64::consts::PI * std::f64::consts::PI * frequency);
        }
    }
    out
}

fn add(a: &[f64; 6], b: &[f64; 6]) -> [f64; 6] {
    std::array::from_fn(|k| a[k] + b[k])
}

fn sub(a: &[f64; 6], b: &[f64; 6]) -> [f64; 6] {
    std::array::from_fn(|k| a[k] - b[k])
}

impl ElasticModel {
    /// Continuous states: the actual pose and its rate.
    pub const STATES: usize = 12;

    pub fn time(&self) -> f64 {
        self.values[elastic::TIME]
    }

    pub fn set_time(&mut self, time: f64) {
        self.values[elastic::TIME] = time;
        self.changed();
    }

    /// Something an evaluation reads has changed: the outputs are out of date, and the last
    /// stage no longer theirs.
    fn changed(&mut self) {
        self.dirty = true;
        self.last_stage = None;
    }

    /// The start time: the inputs are the motion at it.
    pub fn start_at(&mut self, time: f64) {
        self.set_time(time);
        self.inputs_time = time;
    }

    pub fn reachable(&self) -> bool {
        self.reachable
    }

    #[inline]
    pub fn up_to_date(&self) -> bool {
        !self.dirty
    }

    fn command(&self) -> Command {
        let [q, q_dot, q_ddot] =
            [Key::Pose, Key::PoseRate, Key::PoseAcceleration].map(|key| TABLE.read(&self.values, key));
        Command { q, q_dot, q_ddot }.ahead(self.time() - self.inputs_time)
    }

    fn parameters(&self) -> ([f64; 6], [f64; 10], [f64; 2]) {
        (
            TABLE.read(&self.values, Key::Load),
            TABLE.read(&self.values, Key::Platform),
            TABLE.read(&self.values, Key::Spring),
        )
    }

    fn state(&self) -> ([f64; 6], [f64; 6]) {
        (TABLE.read(&self.values, Key::ActualPose), TABLE.read(&self.values, Key::ActualPoseRate))
    }

    fn solve(&self, q: &[f64; 6], q_dot: &[f64; 6], sliders: &SliderMotion) -> Result<ElasticSolution, String> {
        let (load, platform, spring) = self.parameters();
        psu6_equations::elastic_evaluate(q, q_dot, sliders, &load, &platform, &spring).map_err(model_error)
    }

    /// The rig's weight with the platform of the parameters (N).
    fn weight(&self) -> f64 {
        let [gx, gy, gz] = psu6_equations::GRAVITY;
        let mass = self.values[TABLE.range(Key::Platform).start] + psu6_equations::SLIDERS_AND_STRUTS_MASS;
        mass * (gx * gx + gy * gy + gz * gz).sqrt()
    }

    /// The pose at which the model, moving at the commanded rate, has exactly the commanded
    /// acceleration. Newton's method on `M·(q̈(q) − q̈_c) = 0`, its Jacobian the struts'
    /// stiffness `−k·Σ∇l·∇lᵀ` (the geometric and gravity terms are orders of magnitude below,
    /// so each iteration gains that many digits).
    fn quasi_static(&self, command: &Command) -> Result<[f64; 6], String> {
        let sliders = command.sliders()?;
        let stiffness = self.values[elastic::SPRING_PARAMETERS.start];
        let weight = self.weight();
        let mut q = command.q;
        let mut best = f64::INFINITY;
        for _ in 0..30 {
            let solution = self.solve(&q, &command.q_dot, &sliders)?;
            let m = Matrix6::from_fn(|i, j| solution.mass_matrix[i][j]);
            let residual = m * Vector6::from_fn(|i, _| solution.q_ddot[i] - command.q_ddot[i]);
            let size = residual.amax();
            if size <= 1e-12 * weight {
                return Ok(q);
            }
            let improved = size < best;
            if !improved {
                // Rounding sets the floor: accept what double arithmetic allows.
                return if best <= 1e-9 * weight {
                    Ok(q)
                } else {
                    Err(format!(
                        "no elastic equilibrium supplies the commanded acceleration (the residual stops at {best:.3e} N, the rig weighs {weight:.3e} N)"
                    ))
                };
            }
            best = size;
            let gradients = psu6_equations::strut_length_gradients(&q, &sliders).map_err(model_error)?;
            let g = Matrix6::from_fn(|i, j| gradients[i][j]);
            let step = (stiffness * g.transpose() * g).lu().solve(&residual).ok_or_else(|| {
                "no elastic equilibrium: the struts' stiffness matrix is singular at this pose".to_string()
            })?;
            q = add(&q, &step.into());
        }
        Err(format!("no elastic equilibrium: the iteration did not converge (residual {best:.3e} N)"))
    }

    /// Leaving initialization: the state becomes the quasi-static start.
    pub fn initialize(&mut self) -> Result<(), String> {
        let command = self.command();
        let q = self.quasi_static(&command)?;
        TABLE.write(&mut self.values, Key::ActualPose, &q);
        TABLE.write(&mut self.values, Key::ActualPoseRate, &command.q_dot);
        self.started = true;
        self.changed();
        Ok(())
    }

    /// Recomputes the outputs if anything changed (see [`super::Model::update`]).
    pub fn update(&mut self) -> Result<Option<String>, String> {
        if !self.dirty {
            return Ok(None);
        }
        self.dirty = false;
        self.reachable = false;
        check_inputs(&TABLE, &self.values)?;
        let command = self.command();
        // Bit for bit what evaluating gives: the same function of the same numbers.
        if let Some(LastStage { sliders, solution }) = self.last_stage.take() {
            return self.publish(&command, &sliders, &solution);
        }
        let sliders = command.sliders()?;
        if !self.started {
            let q = self.quasi_static(&command)?;
            TABLE.write(&mut self.values, Key::ActualPose, &q);
            TABLE.write(&mut self.values, Key::ActualPoseRate, &command.q_dot);
        }
        let (q, q_dot) = self.state();
        let solution = self.solve(&q, &q_dot, &sliders)?;
        self.publish(&command, &sliders, &solution)
    }

    /// The outputs of an evaluation at the current state, unless one overflowed.
    fn publish(
        &mut self,
        command: &Command,
        sliders: &SliderMotion,
        solution: &ElasticSolution,
    ) -> Result<Option<String>, String> {
        let (q, _) = self.state();
        let pose_error = sub(&q, &command.q);
        let outputs = [&sliders.s, &solution.forces, &pose_error, &solution.tensions, &solution.q_ddot];
        // As the rigid model's: one check of all, the name only for an output that overflowed.
        if !all_finite_arrays(&outputs) {
            let groups: [(Key, &[f64]); 5] = std::array::from_fn(|i| (OUTPUTS[i], &outputs[i][..]));
            let name = TABLE.first_non_finite(&groups).map(|(name, _)| name).unwrap_or_default();
            return Err(format!("output {name} overflowed: the inputs or the state are too large"));
        }
        for (key, group) in OUTPUTS.iter().zip(outputs) {
            TABLE.write(&mut self.values, *key, group);
        }
        self.mass_matrix = solution.mass_matrix;
        self.frequencies_current = false;
        self.derivatives_known = false;
        self.reachable = true;
        let time = self.time();
        Ok(track_stroke(&mut self.outside_stroke, time, &sliders.s))
    }

    /// √eig(M⁻¹·K_e)/2π at the current state, into the outputs.
    /// From the last evaluation's mass matrix and slider positions: nothing is evaluated twice.
    fn update_frequencies(&mut self) {
        if self.frequencies_current || !self.reachable || self.dirty {
            return;
        }
        let (q, _) = self.state();
        let sliders =
            SliderMotion { s: TABLE.read(&self.values, Key::SliderPosition), s_dot: [0.0; 6], s_ddot: [0.0; 6] };
        let Ok(gradients) = psu6_equations::strut_length_gradients(&q, &sliders) else { return };
        let mass = Matrix6::from_fn(|i, j| self.mass_matrix[i][j]);
        let g = Matrix6::from_fn(|i, j| gradients[i][j]);
        let stiffness = self.values[elastic::SPRING_PARAMETERS.start] * g.transpose() * g;
        if let Ok(frequencies) = psu6_model::elastic::generalized_frequencies(&mass, &stiffness) {
            if frequencies.iter().all(|f| f.is_finite()) {
                TABLE.write(&mut self.values, Key::NaturalFrequency, &frequencies);
                self.frequencies_current = true;
            }
        }
    }

    avx_dispatched_method! {
        /// A co-simulation step to `time`: the state integrated with the commanded motion
        /// extrapolated from the step's start; the outputs are then those at `time`.
        pub fn step_to / step_to_avx => step_to_baseline (&mut self, time: f64) -> Result<(), String>
    }

    #[inline(always)]
    fn step_to_baseline(&mut self, time: f64) -> Result<(), String> {
        let span = time - self.time();
        // Inputs without a motion (NaN, out of reach): the state holds, time goes on, and the
        // evaluation after the step says why (Warning, reachable false), as in the rigid model.
        let start = self.command();
        let start_sliders = check_inputs(&TABLE, &self.values).ok().and_then(|()| start.sliders().ok());
        let Some(start_sliders) = start_sliders.filter(|_| self.started) else {
            self.set_time(time);
            return Ok(());
        };
        let tolerance = self.values[elastic::INTEGRATOR_TOLERANCE];
        let (q, q_dot) = self.state();
        // The state as its deviation from the command: well scaled for the error control.
        let mut y = [0.0; 12];
        y[..6].copy_from_slice(&sub(&q, &start.q));
        y[6..].copy_from_slice(&sub(&q_dot, &start.q_dot));
        // Deviations below the static deflection of the rig's weight count as that large, and
        // rates as that deflection per millisecond.
        let stiffness = self.values[elastic::SPRING_PARAMETERS.start];
        let deflection = self.weight() / stiffness;
        // The integrator asks only for finite numbers: a plain comparison is their maximum.
        let larger = |a: f64, b: f64| if a > b { a } else { b };
        let norm = |estimate: &[f64; 12], before: &[f64; 12], after: &[f64; 12]| {
            let block = |first: usize, floor: f64| {
                let (mut scale, mut error) = (floor, 0.0);
                for i in first..first + 6 {
                    scale = larger(scale, larger(before[i].abs(), after[i].abs()));
                    error = larger(error, estimate[i].abs());
                }
                error / (tolerance * scale)
            };
            larger(block(0, deflection), block(6, deflection * 1e3))
        };
        // The candidate solution's stage at the span's end evaluates everything the outputs
        // need: the last of them is the outputs' evaluation after the step.
        let mut at_end: Option<([f64; 12], ElasticSolution)> = None;
        // The sliders of the last stage's time: two stages share the step's end, and the first
        // stage the step's start, whose sliders are above.
        let mut sliders_at = (0.0, start_sliders);
        let (load, platform, spring) = self.parameters();
        let derivative = |tau: f64, y: &[f64; 12], candidate: bool, dy: &mut [f64; 12]| -> Result<(), String> {
            let (command_q, command_q_dot) = extrapolated(&start.q, &start.q_dot, &start.q_ddot, tau);
            if sliders_at.0 != tau {
                // Into place, not through a Result of the whole motion.
                sliders_at.0 = tau;
                // The extrapolated command of finite inputs: finite, or an overflow that the
                // acceleration's check below reports.
                match psu6_equations::slider_motion_unchecked(&command_q, &command_q_dot, &start.q_ddot) {
                    Ok(motion) => sliders_at.1 = motion,
                    Err(e) => return Err(command_error(e)),
                }
            }
            let sliders = &sliders_at.1;
            // y is the deviation from the command and its rate.
            let q: [f64; 6] = std::array::from_fn(|k| command_q[k] + y[k]);
            let q_dot: [f64; 6] = std::array::from_fn(|k| command_q_dot[k] + y[6 + k]);
            let q_ddot = if candidate && tau == span {
                let solution = match psu6_equations::elastic_evaluate(&q, &q_dot, sliders, &load, &platform, &spring) {
                    Ok(solution) => solution,
                    Err(e) => return Err(model_error(e)),
                };
                at_end = Some((*y, solution));
                solution.q_ddot
            } else {
                // The parameters and load were checked at the step's start, the state is the
                // integrator's (a non-finite one gives a non-finite q̈, named below).
                psu6_equations::elastic_acceleration_unchecked(&q, &q_dot, sliders, &load, &platform, &spring)
                    .map_err(model_error)?
            };
            if !psu6_model::signals::all_finite(&q_ddot) {
                return Err("the elastic model's acceleration overflowed: the inputs or the state are too large".into());
            }
            for k in 0..6 {
                dy[k] = y[6 + k];
                dy[6 + k] = q_ddot[k] - start.q_ddot[k];
            }
            Ok(())
        };
        let mut step_size = if self.step_size > 0.0 { self.step_size } else { span };
        match integrator::integrate(derivative, (0.0, span), &mut y, &mut step_size, norm) {
            Ok(_) => {}
            Err(Stop::Derivative { t, error }) => {
                return Err(format!("at t = {}: {error}", psu6_model::display_time(self.time() + t)))
            }
            Err(Stop::StepSize { t, h }) => {
                return Err(format!(
                    "at t = {}: the integrator's step fell to {h:e} s (integrator_tolerance too tight, or the motion too violent)",
                    psu6_model::display_time(self.time() + t)
                ))
            }
            Err(Stop::Budget { t }) => {
                return Err(format!(
                    "at t = {}: the integrator took {} steps and did not reach the step's end: make the communication step shorter",
                    psu6_model::display_time(self.time() + t),
                    integrator::MAX_STEPS
                ))
            }
        }
        let end = start.ahead(span);
        let deviation: [f64; 6] = y[..6].try_into().expect("six");
        let rate: [f64; 6] = y[6..].try_into().expect("six");
        TABLE.write(&mut self.values, Key::ActualPose, &add(&end.q, &deviation));
        TABLE.write(&mut self.values, Key::ActualPoseRate, &add(&end.q_dot, &rate));
        self.step_size = step_size;
        self.set_time(time);
        // The last stage evaluated is the solution's at the span's end (its sliders the last ones
        // computed) when its state is the one accepted; kept after `set_time`, which drops it.
        let (sliders_time, sliders) = sliders_at;
        if let Some((at, solution)) = at_end {
            if at == y && sliders_time == span {
                self.last_stage = Some(LastStage { sliders, solution });
            }
        }
        Ok(())
    }

    pub fn states(&self, x: &mut [f64]) {
        x.copy_from_slice(&self.values[elastic::STATES]);
    }

    pub fn set_states(&mut self, x: &[f64]) -> Result<(), String> {
        if let Some(k) = x.iter().position(|v| !v.is_finite()) {
            let name = TABLE.name(elastic::STATES.start + k).expect("a state");
            return Err(format!("state {name} is {}", x[k]));
        }
        self.values[elastic::STATES].copy_from_slice(x);
        self.changed();
        Ok(())
    }

    /// The actual pose's rate and acceleration; an evaluation it makes puts its stroke notice,
    /// if any, in `notice`.
    pub fn derivatives(&mut self, dx: &mut [f64], notice: &mut Option<String>) -> Result<(), String> {
        *notice = self.update()?;
        if !self.reachable {
            return Err("the state has no valid derivatives".into());
        }
        dx[..6].copy_from_slice(&self.values[TABLE.range(Key::ActualPoseRate)]);
        dx[6..].copy_from_slice(&self.values[TABLE.range(Key::ActualPoseAcceleration)]);
        Ok(())
    }

    /// FMI's directional (or, with `adjoint`, adjoint) derivative of `unknowns` (outputs, state
    /// derivatives, states) with respect to `knowns` (states, inputs), after initialization.
    pub fn derivative(
        &mut self,
        (unknowns, knowns): (&[u32], &[u32]),
        (seed, sensitivity): (&[f64], &mut [f64]),
        adjoint: bool,
        notice: &mut Option<String>,
    ) -> Result<(), String> {
        let tables = (&DERIVATIVE_ROWS, &DERIVATIVE_COLUMNS);
        let what = ["an output, state or state derivative", "a state or an input"];
        self.rows_of.check(tables, (unknowns, knowns), (&TABLE, what))?;
        if !self.started {
            return Err("derivatives are given after initialization (before it the state follows the inputs)".into());
        }
        self.output_derivatives(notice)?;
        self.rows_of.contract(&self.derivatives.0, tables, (unknowns, knowns), (seed, sensitivity), adjoint);
        Ok(())
    }

    fn output_derivatives(&mut self, notice: &mut Option<String>) -> Result<&ElasticOutputDerivatives, String> {
        *notice = self.update()?;
        if !self.reachable {
            return Err("the inputs or the state have no valid solution, so there are no derivatives".into());
        }
        if !self.derivatives_known {
            let command = self.command();
            let sliders = command.sliders()?;
            let (q, q_dot) = self.state();
            let (load, platform, spring) = self.parameters();
            let elastic = psu6_equations::elastic_derivatives(&q, &q_dot, &sliders, &load, &platform, &spring)
                .map_err(model_error)?;
            // The sliders' motion as the rigid inverse kinematics of the commanded motion.
            let mut rigid = psu6_equations::Derivatives::ZERO;
            psu6_equations::evaluate_derivatives(
                &command.q,
                &command.q_dot,
                &command.q_ddot,
                &load,
                &platform,
                &mut rigid,
            )
            .map_err(|e| format!("the commanded pose: {}", describe(&e)))?;
            let lead = self.time() - self.inputs_time;
            let stiffness = spring[0];
            self.derivatives.fill(&elastic, &rigid, stiffness, lead);
            self.derivatives_known = true;
        }
        Ok(&self.derivatives)
    }

    /// Checks the parameters before leaving initialization.
    pub fn check_parameters(&self) -> Result<(), String> {
        let [stiffness, damping] = TABLE.read(&self.values, Key::Spring);
        if !(stiffness > 0.0 && stiffness <= psu6_model::geometry::MAX_STIFFNESS) {
            return Err(format!(
                "strut_stiffness: must be positive and at most {:e} N/m, found {stiffness}",
                psu6_model::geometry::MAX_STIFFNESS
            ));
        }
        if !(0.0..=psu6_model::geometry::MAX_MAGNITUDE).contains(&damping) {
            return Err(format!("strut_damping: must be finite and not negative, found {damping}"));
        }
        let tolerance = self.values[elastic::INTEGRATOR_TOLERANCE];
        if !(1e-13..=1e-2).contains(&tolerance) {
            return Err(format!("integrator_tolerance: must be in [1e-13, 1e-2], found {tolerance}"));
        }
        check_platform(&TABLE.read(&self.values, Key::Platform))
    }

    #[inline]
    pub fn get_real(&mut self, vr: u32) -> Result<f64, AccessError> {
        if real_signal(&Self::ACCESS, vr)?.key == Key::NaturalFrequency {
            self.update_frequencies();
        }
        Ok(self.values[vr as usize])
    }

    /// Real signals `run`, if they all are Real, as `get_real` reads each.
    #[inline]
    pub fn real_run(&mut self, run: std::ops::Range<usize>) -> Option<&[f64]> {
        if !super::all_real(&REALS_BEFORE, &run) {
            return None;
        }
        let frequencies = TABLE.range(Key::NaturalFrequency);
        if run.start < frequencies.end && frequencies.start < run.end {
            self.update_frequencies();
        }
        Some(&self.values[run])
    }

    pub fn set_reals(&mut self, refs: &[u32], values: &[f64], settable: Settable) -> Result<(), (u32, AccessError)> {
        if !refs.is_empty() {
            self.changed();
        }
        let time = self.time();
        super::write_reals(
            (&mut self.values, &Self::ACCESS, elastic::INPUTS),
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
        for v in self.values.iter().chain([&self.inputs_time, &self.step_size]) {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        bytes.extend([self.reachable, self.dirty, self.started].map(u8::from));
        bytes.extend(self.outside_stroke.flags().map(u8::from));
        bytes
    }

    /// The model of serialized bytes, checked as the rigid model's are.
    pub fn from_bytes(bytes: &[u8]) -> Result<ElasticModel, String> {
        let body = state_body(bytes, Self::MAGIC, Self::SERIALIZED_SIZE)?;
        let (values, rest) = read_numbers::<{ elastic::SIGNALS }>(&TABLE, body, (0, ""))?;
        let ([inputs_time, step_size], flags) =
            read_numbers::<2>(&TABLE, rest, (elastic::SIGNALS, "the integrator's state"))?;
        if step_size < 0.0 {
            return Err(format!("the integrator's step size {step_size} is negative"));
        }
        let [reachable, _, started, a, b, c, d, e, f] = read_flags::<9>(flags)?;
        // The mass matrix, natural frequencies and derivatives are evaluated again before they
        // are read, as the outputs.
        let outside_stroke = OutsideStroke::from_flags([a, b, c, d, e, f]);
        Ok(ElasticModel {
            values,
            reachable,
            dirty: true,
            started,
            outside_stroke,
            inputs_time,
            step_size,
            ..Self::default()
        })
    }

    const MAGIC: &'static [u8] = b"psu6-elastic-s-1";

    /// Each signal's role and type by value reference.
    pub const ACCESS: [Access; elastic::SIGNALS] = TABLE.access();
    /// Magic, rig fingerprint, values, inputs' time, step size, flags (reachable, dirty, started, six
    /// outside-stroke).
    pub const SERIALIZED_SIZE: usize = 16 + 16 + 8 * (elastic::SIGNALS + 2) + 3 + 6;
}

#[cfg(test)]
mod tests {
    use super::*;
    use psu6_model::sample::{random_load, random_motion, SplitMix64};

    fn rig() -> psu6_model::Rig {
        std::env::var_os("PSU6_GEOMETRY")
            .map_or_else(psu6_model::Rig::wind_tunnel, |p| psu6_model::Rig::from_file(p).unwrap())
    }

    /// The unknowns, by value reference: what the derivative tables give rows to.
    fn unknowns() -> Vec<u32> {
        (0..elastic::SIGNALS as u32).filter(|&vr| DERIVATIVE_ROWS.of(vr) != super::super::NONE).collect()
    }

    fn knowns() -> Vec<u32> {
        elastic::STATES.chain(elastic::INPUTS).map(|vr| vr as u32).collect()
    }

    /// The unknowns' values at the model's state and inputs.
    fn values(model: &mut ElasticModel, unknowns: &[u32]) -> Vec<f64> {
        let mut out = vec![0.0; unknowns.len()];
        model.update().unwrap();
        let mut dx = [0.0; 12];
        model.derivatives(&mut dx, &mut None).unwrap();
        for (v, &vr) in out.iter_mut().zip(unknowns) {
            *v = model.get_real(vr).unwrap();
        }
        out
    }

    /// A model initialized and evaluated at its defaults; None for a rig without an elastic model.
    fn initialized() -> Option<ElasticModel> {
        psu6_equations::SPRING_DEFAULT?;
        let mut model = ElasticModel::default();
        model.initialize().unwrap();
        model.update().unwrap();
        Some(model)
    }

    /// The state derivatives' call (model exchange's usual first call after a change), when it
    /// evaluates, gives the evaluation's stroke notice.
    #[test]
    fn the_state_derivatives_give_the_stroke_notice_of_their_evaluation() {
        let Some(mut model) = initialized() else { return };
        let pitch = TABLE.range(Key::Pose).start as u32 + 4;
        model.set_reals(&[pitch], &[0.52], Settable::Inputs).unwrap();
        let (mut dx, mut notice) = ([0.0; 12], None);
        model.derivatives(&mut dx, &mut notice).unwrap();
        assert!(notice.as_deref().is_some_and(|n| n.contains("slider 2")), "{notice:?}");
        assert_eq!(model.update().unwrap(), None, "reported once");
    }

    /// A finite load too large for the outputs: an error naming the output, not a valid state.
    #[test]
    fn finite_inputs_that_overflow_the_outputs_are_named() {
        let Some(mut model) = initialized() else { return };
        let load: Vec<u32> = TABLE.range(Key::Load).map(|vr| vr as u32).collect();
        model.set_reals(&load, &[1.7e308; 6], Settable::Inputs).unwrap();
        let error = model.update().unwrap_err();
        assert!(error.starts_with("output F") && error.contains("overflowed"), "{error}");
        assert!(!model.reachable);
    }

    /// After a step the outputs are the integrator's last stage, bit for bit what evaluating
    /// again gives; after any change (an input, a state, the time) they are evaluated again.
    #[test]
    fn the_last_stage_serves_the_outputs_only_until_something_changes() {
        if psu6_equations::SPRING_DEFAULT.is_none() {
            return;
        }
        let rig = rig();
        let mut rng = SplitMix64::new(8);
        let motion = random_motion(&rig, &mut rng);
        let inputs = psu6_model::signals::rigid::inputs(&motion, &random_load(&mut rng, 300.0, 60.0));
        let input_refs: Vec<u32> = elastic::INPUTS.map(|vr| vr as u32).collect();
        let mut model = ElasticModel::default();
        model.set_reals(&input_refs, &inputs, Settable::InputsAndParameters).unwrap();
        model.initialize().unwrap();
        model.update().unwrap();
        model.step_to(1e-3).unwrap();
        assert!(model.last_stage.is_some(), "the step's last stage is the solution's");
        let outputs = |model: &ElasticModel| model.values;
        let evaluated_again = |model: &ElasticModel| {
            let mut again = *model;
            again.last_stage = None;
            again.update().unwrap();
            outputs(&again)
        };
        let mut stepped = model;
        stepped.update().unwrap();
        assert_eq!(outputs(&stepped), evaluated_again(&model));
        type Change = fn(&mut ElasticModel);
        let changes: [(&str, Change); 3] = [
            ("an input", |m| {
                let load_x = TABLE.range(Key::Load).start as u32;
                m.set_reals(&[load_x], &[2500.0], Settable::Inputs).unwrap()
            }),
            ("a state", |m| {
                let mut x = [0.0; 12];
                m.states(&mut x);
                x[0] += 1e-6;
                m.set_states(&x).unwrap()
            }),
            ("the time", |m| m.set_time(1.5e-3)),
        ];
        for (what, change) in changes {
            let mut changed = model;
            change(&mut changed);
            let expected = evaluated_again(&changed);
            changed.update().unwrap();
            assert_eq!(outputs(&changed), expected, "{what}");
            assert_ne!(outputs(&changed), outputs(&stepped), "{what}: not the step's outputs");
        }
    }

    /// Against central differences of the model's own values, states and inputs moved one at
    /// a time; the adjoint against the transpose.
    #[test]
    fn elastic_derivatives_are_central_differences_and_the_adjoint_their_transpose() {
        if psu6_equations::SPRING_DEFAULT.is_none() {
            return;
        }
        let rig = rig();
        let mut rng = SplitMix64::new(21);
        let (unknowns, knowns) = (unknowns(), knowns());
        let mut worst = 0.0f64;
        for _ in 0..4 {
            let motion = random_motion(&rig, &mut rng);
            let load = random_load(&mut rng, 300.0, 60.0);
            let mut model = ElasticModel::default();
            let inputs = psu6_model::signals::rigid::inputs(&motion, &load);
            let input_refs: Vec<u32> = elastic::INPUTS.map(|vr| vr as u32).collect();
            model.set_reals(&input_refs, &inputs, Settable::InputsAndParameters).unwrap();
            model.initialize().unwrap();
            // A deflected state, so that the struts' dynamics matter.
            let mut x = [0.0; 12];
            model.states(&mut x);
            for (k, v) in x.iter_mut().enumerate() {
                *v += if k < 6 { 2e-5 } else { 1e-3 } * rng.symmetric();
            }
            model.set_states(&x).unwrap();
            let mut jacobian = vec![vec![0.0; knowns.len()]; unknowns.len()];
            for (c, &known) in knowns.iter().enumerate() {
                let mut column = vec![0.0; unknowns.len()];
                model.derivative((&unknowns, &[known]), (&[1.0], &mut column), false, &mut None).unwrap();
                for (row, v) in jacobian.iter_mut().zip(&column) {
                    row[c] = *v;
                }
            }
            for (c, &known) in knowns.iter().enumerate() {
                let base = model.values[known as usize];
                let h = 1e-6
                    * base.abs().max(match c {
                        0..12 => 1e-2,
                        30.. => 100.0,
                        _ => 1.0,
                    });
                let at = |delta: f64| {
                    let mut moved = model;
                    if c < 12 {
                        let mut x = x;
                        x[c] += delta;
                        moved.set_states(&x).unwrap();
                    } else {
                        moved.set_reals(&[known], &[base + delta], Settable::Inputs).unwrap();
                    }
                    values(&mut moved, &unknowns)
                };
                let (plus, minus) = (at(h), at(-h));
                for (o, row) in jacobian.iter().enumerate() {
                    let central = (plus[o] - minus[o]) / (2.0 * h);
                    let scale = row.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
                    let error = (row[c] - central).abs() / scale;
                    assert!(
                        error < 1e-4,
                        "{} by {}: {} against {central}",
                        TABLE.name(unknowns[o] as usize).unwrap(),
                        TABLE.name(known as usize).unwrap(),
                        row[c]
                    );
                    worst = worst.max(error);
                }
            }
            for (o, &unknown) in unknowns.iter().enumerate() {
                let mut row = vec![0.0; knowns.len()];
                model.derivative((&[unknown], &knowns), (&[1.0], &mut row), true, &mut None).unwrap();
                for (c, v) in row.iter().enumerate() {
                    assert!((v - jacobian[o][c]).abs() <= 1e-12 * jacobian[o][c].abs().max(1e-300));
                }
            }
        }
        eprintln!("worst |∂ − central difference| {worst:.2e} of each unknown's largest derivative");
        assert!(worst < 1e-6, "{worst:e}");
    }
}
