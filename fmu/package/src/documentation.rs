//! documentation/index.html: variables, units, conventions and the rig's numbers.

use crate::description::{Rig, START_TIME, STEP_SIZE, STOP_TIME};
use crate::variables::{Causality, Kind, Model};

fn escape(text: &str) -> String {
    text.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// The model's section of the page.
fn what_it_computes(model: Model) -> &'static str {
    match model {
        Model::Rigid => {
            r#"<p>Inputs are the platform pose, its rates and accelerations and the aerodynamic load; outputs are
the slider positions, velocities, accelerations and the slider driving forces, computed by closed-form
Lagrange equations generated for this rig. The outputs are algebraic functions of the current inputs:
there are no states. In co-simulation the inputs held over a step [t, t+h] are the motion at its start:
the outputs after the step are those of the commanded motion extrapolated to t+h (pose
q + q̇·h + ½·q̈·h², rate q̇ + q̈·h), so they describe the time they are reported at. With zero rates and
accelerations they are those of the inputs held.</p>
<p>Directional and adjoint derivatives of the 25 Real outputs with respect to the 24 inputs are exact:
generated from the same equations (forward mode), the forces' through the solve, the condition
number's from the Jacobian's extreme singular vectors. <code>jacobian_condition</code> is the exact
2-norm condition number, computed when it is read. ModelStructure lists the inputs each output
depends on as the generator reads them off the equations.</p>"#
        }
        Model::Elastic => {
            r#"<p>The paper's simplified flexible dynamics: the struts are axial springs and dampers (stiffness
<code>strut_stiffness</code> = E·A/l0, damping <code>strut_damping</code>), everything else is rigid.
The pose inputs are the <em>commanded</em> motion; the sliders follow its rigid inverse kinematics
exactly. The continuous states are the platform's actual pose <code>actual_*</code> and its rate
<code>actual_*_dot</code>; the closed-form Lagrange equations generated for this rig give the actual
acceleration and the slider forces F, which ripple with the struts' elastic oscillation.
<code>pose_error_*</code> = actual − commanded; N<i>i</i> is strut <i>i</i>'s tension;
<code>natural_frequency_*</code> (Hz, ascending) are √eig(M⁻¹·K)/2π at the current state, M the mass
matrix in q, K = k·Σ∇l·∇lᵀ (computed when read).</p>
<p>Initialization starts quasi-statically: the state's rate is the commanded rate and its pose the
elastic equilibrium that supplies exactly the commanded acceleration (no start-up transient).
In model exchange the importer integrates the states. In co-simulation the FMU integrates them over
each step [t, t+h] with Verner's embedded Runge–Kutta 6(5) pair (relative accuracy
<code>integrator_tolerance</code>, default 1e-5), the commanded motion extrapolated from the inputs at
t (pose q + q̇·τ + ½·q̈·τ², rate q̇ + q̈·τ); the outputs after the step are those at t+h.</p>
<p>After initialization, directional and adjoint derivatives of the outputs, states and state
derivatives with respect to the states and the inputs are exact: generated from the same equations
(forward mode) through the solve for the acceleration, the natural frequencies' from their
eigenvectors (where they are simple).</p>"#
        }
    }
}

/// The page; `geometry` holds the rig's numbers as (quantity, value) rows.
pub fn index_html(rig: &Rig, geometry: &[(String, String)]) -> String {
    let mut rows = String::new();
    for v in rig.variables() {
        let unit = v.quantity.unit().map(|u| {
            let display = u.display.map(|d| format!(" (shown in {d})")).unwrap_or_default();
            format!("{}{display}", u.name)
        });
        let start = match v.causality {
            Causality::Input => "0".to_string(),
            Causality::Parameter => format!("{:?}", rig.parameter_start(&v)),
            _ => String::new(),
        };
        let causality = v.causality.name();
        let kind = match v.kind {
            Kind::Real => "Real",
            Kind::Boolean => "Boolean",
        };
        rows += &format!(
            "<tr><td><code>{}</code></td><td>{}</td><td>{causality}</td><td>{kind}</td><td>{}</td><td>{start}</td><td>{}</td></tr>\n",
            escape(&v.name),
            v.value_reference,
            unit.unwrap_or_else(|| "1".into()),
            escape(&v.description)
        );
    }
    let geometry_rows: String = geometry
        .iter()
        .map(|(k, v)| format!("<tr><td>{}</td><td><code>{}</code></td></tr>\n", escape(k), escape(v)))
        .collect();
    format!(
        r#"<!DOCTYPE html>
<html lang="en">
<head><meta charset="utf-8"><title>{name}: 6-PSU manipulator FMU</title>
<style>body {{ font-family: sans-serif; max-width: 70em; margin: 2em auto; }} td, th {{ border-bottom: 1px solid #ccc; padding: 0.2em 0.6em; text-align: left; }} table {{ border-collapse: collapse; }}</style>
</head>
<body>
<h1>{name}</h1>
<p>{description}</p>
<p>Generated by {tool}. GUID / instantiation token <code>{guid}</code>.</p>

<h2>What it computes</h2>
{computes}

<h2>Conventions</h2>
<ul>
<li>Pose q = (x, y, z, roll α, pitch β, yaw γ). O0 = home position + (x, y, z), base axes.</li>
<li>R = Rz(γ)·Ry(β)·Rx(α): α about Xb, then β about Yb, then γ about Zb (fixed axes).</li>
<li><code>*_dot</code>, <code>*_ddot</code> are the time derivatives of these six numbers (Euler-angle rates, not body rates).</li>
<li>L<i>i</i> is slider <i>i</i>'s position s along its rail from the rail point; F<i>i</i> is the actuator force on slider <i>i</i> along the rail direction.</li>
<li>The load is a force and a moment on the model at O0, in platform axes.</li>
<li>Angles are in rad (displayed in deg); all units SI.</li>
</ul>

<h2>Invalid inputs</h2>
<p>A NaN or infinite input, a pose a strut cannot reach, a singular Jacobian, or finite inputs so
large that an output overflows never yield NaN or infinity with status OK: <code>reachable</code> becomes false, every Real output keeps its last valid
value, the call that evaluates (doStep, or a get after a set) returns Warning, and the log
(category <code>logStatusWarning</code>) names the input, the chain or the output. Reading
<code>reachable</code> alone returns OK: it is how an importer asks. Parameters outside physical
limits (non-positive mass, inertia not positive definite or breaking the triangle inequality) make
exitInitializationMode return Error with the parameter named.</p>

<h2>Default experiment</h2>
<p>{START_TIME} to {STOP_TIME} s, step {STEP_SIZE} s.</p>

<h2>Variables</h2>
<table>
<tr><th>name</th><th>value ref.</th><th>causality</th><th>type</th><th>unit</th><th>start</th><th>description</th></tr>
{rows}</table>

<h2>The rig</h2>
<table>
{geometry_rows}</table>
</body>
</html>
"#,
        computes = what_it_computes(rig.model),
        name = escape(&rig.name),
        description = escape(&rig.description),
        tool = escape(&rig.generation_tool),
        guid = escape(&rig.guid),
    )
}
