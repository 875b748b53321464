//! `psu6 check`: what a test engineer wants to know of a geometry before building it.

use std::fmt::Write as _;

use nalgebra::Vector6;
use psu6_model::mobility::{gruebler_count, numeric_mobility};
use psu6_model::{Motion, Rig, Wrench};

use crate::simulate::Samples;

fn condition(rig: &Rig, q: &Vector6<f64>) -> Result<f64, String> {
    Ok(psu6_model::kinematics::condition_number(&rig.jacobian(q).map_err(|e| e.to_string())?))
}

/// For each slider that leaves its stroke: how far at most, and when (time, slider positions).
pub fn stroke_excursions<'a>(rig: &Rig, samples: impl IntoIterator<Item = (f64, &'a [f64; 6])>) -> Vec<String> {
    let mut worst: [Option<(f64, f64)>; 6] = [None; 6];
    for (t, s) in samples {
        for (i, chain) in rig.chains.iter().enumerate() {
            let Some([low, high]) = chain.stroke else { continue };
            let beyond = psu6_model::geometry::stroke_excess([low, high], s[i]);
            if beyond > 0.0 && worst[i].is_none_or(|(b, _)| beyond > b) {
                worst[i] = Some((beyond, t));
            }
        }
    }
    worst
        .iter()
        .enumerate()
        .filter_map(|(i, w)| {
            let (beyond, t) = (*w)?;
            let [low, high] = rig.chains[i].stroke?;
            Some(format!(
                "slider {} leaves its stroke [{low}, {high}] m, by up to {:.1} mm (t = {})",
                i + 1,
                beyond * 1e3,
                psu6_model::display_time(t)
            ))
        })
        .collect()
}

/// What `psu6 check` found.
pub struct Report {
    pub text: String,
    /// Sliders that the motion takes out of their stroke ([`stroke_excursions`]).
    pub outside_stroke: Vec<String>,
}

/// The report; errors name the time and chain of a sample without solution.
pub fn report(rig: &Rig, samples: &Samples, motion_name: &str) -> Result<Report, String> {
    let mut out = String::new();
    let home = Vector6::zeros();
    let g = gruebler_count();
    writeln!(out, "rig `{}`: geometry valid", rig.name).unwrap();
    writeln!(
        out,
        "mobility: Kutzbach-Grübler M = {}·({} − {} − 1) + {} − {} = {}; numeric: loop-closure null space of dimension {} at home",
        g.order,
        g.bodies,
        g.joints,
        g.joint_freedoms,
        g.redundant_constraints,
        g.mobility,
        numeric_mobility(rig, &home).map_err(|e| e.to_string())?
    )
    .unwrap();
    let s = rig.slider_positions(&home).map_err(|e| e.to_string())?;
    let f = rig.slider_forces(&rig.platform, &Motion::default(), &Wrench::default()).map_err(|e| e.to_string())?;
    writeln!(out, "home pose (static):").unwrap();
    for i in 0..6 {
        writeln!(out, "  slider {}: s = {:+.6} m, F = {:+.4} N", i + 1, s[i], f[i]).unwrap();
    }
    writeln!(out, "Jacobian condition number at home: {:.4}", condition(rig, &home)?).unwrap();

    // Over the motion, with the numeric model.
    let mut min_angle = (f64::INFINITY, 0usize, 0.0);
    let mut s_range = [(f64::INFINITY, f64::NEG_INFINITY); 6];
    let (mut peak_force, mut peak_speed, mut peak_power) = ([0.0f64; 6], [0.0f64; 6], [0.0f64; 6]);
    let mut positions = Vec::with_capacity(samples.time.len());
    for (t, u) in samples.time.iter().zip(&samples.inputs) {
        let (motion, load) = psu6_model::signals::rigid::motion_and_load(u);
        let at = |e: &dyn std::fmt::Display| format!("{motion_name}, t = {}: {e}", psu6_model::display_time(*t));
        let kin = rig.kinematics(&motion).map_err(|e| at(&e))?;
        let forces = rig.inverse_dynamics(&rig.platform, &kin, &load).map_err(|e| at(&e))?;
        positions.push(<[f64; 6]>::from(kin.slider_positions()));
        for (i, ck) in kin.chains.iter().enumerate() {
            if ck.strut_rail_angle < min_angle.0 {
                min_angle = (ck.strut_rail_angle, i + 1, *t);
            }
            s_range[i] = (s_range[i].0.min(ck.s), s_range[i].1.max(ck.s));
            peak_force[i] = peak_force[i].max(forces[i].abs());
            peak_speed[i] = peak_speed[i].max(ck.s_dot.abs());
            peak_power[i] = peak_power[i].max((forces[i] * ck.s_dot).abs());
        }
    }
    writeln!(
        out,
        "over the {motion_name} motion ({} samples, {} to {} s):",
        samples.time.len(),
        samples.time[0],
        samples.time.last().unwrap()
    )
    .unwrap();
    writeln!(
        out,
        "  minimum strut-to-rail angle: {:.3}° (chain {}, t = {} s; validation needs ≥ {}°)",
        min_angle.0.to_degrees(),
        min_angle.1,
        min_angle.2,
        psu6_model::geometry::MIN_STRUT_RAIL_ANGLE_DEG
    )
    .unwrap();
    writeln!(out, "  slider   s min (m)    s max (m)   stroke used   peak |F| (N)  peak |ṡ| (m/s)  peak |F·ṡ| (W)")
        .unwrap();
    for i in 0..6 {
        let (low, high) = s_range[i];
        let used = match rig.chains[i].stroke {
            Some([a, b]) if low >= a && high <= b => format!("{:>9.1} %", 100.0 * (high - low) / (b - a)),
            Some([a, b]) => format!("OUTSIDE [{a}, {b}]"),
            None => "no stroke".to_string(),
        };
        writeln!(
            out,
            "  {:>6}  {:>+10.6}  {:>+10.6}  {used:>12}  {:>12.4}  {:>14.6}  {:>14.4}",
            i + 1,
            low,
            high,
            peak_force[i],
            peak_speed[i],
            peak_power[i]
        )
        .unwrap();
    }
    if rig.strut.elasticity.is_some() {
        elastic_report(&mut out, rig, samples, motion_name)?;
    }
    let outside_stroke = stroke_excursions(rig, samples.time.iter().copied().zip(&positions));
    Ok(Report { text: out, outside_stroke })
}

/// The elastic struts: natural frequencies at home and over the motion, the peak pose error
/// and the peak force ripple (elastic − rigid), from the elastic FMUs' own core.
fn elastic_report(out: &mut String, rig: &Rig, samples: &Samples, motion_name: &str) -> Result<(), String> {
    use psu6_model::elastic::{Spring, State};
    let spring = Spring::of(rig).expect("the rig has elastic struts");
    let at_rest = Motion::default();
    let q = rig.quasi_static_pose(&rig.platform, &spring, &at_rest, &Wrench::default()).map_err(|e| e.to_string())?;
    let sliders = rig.slider_command(&at_rest).map_err(|e| e.to_string())?;
    let home = rig
        .natural_frequencies(&rig.platform, &spring, &State { q, q_dot: Vector6::zeros() }, &sliders)
        .map_err(|e| e.to_string())?;
    writeln!(out, "elastic struts: k = E·A/l0 = {:.4e} N/m, c = {} N·s/m", spring.stiffness, spring.damping).unwrap();
    let list = |f: &[f64; 6]| f.iter().map(|v| format!("{v:.2}")).collect::<Vec<_>>().join(", ");
    writeln!(out, "  natural frequencies at home (Hz): {}", list(&home)).unwrap();
    writeln!(
        out,
        "  static deflection at home: {:.3} µm, {:.3} µrad",
        q.fixed_rows::<3>(0).amax() * 1e6,
        q.fixed_rows::<3>(3).amax() * 1e6
    )
    .unwrap();
    let rows = crate::simulate::run_elastic(samples).map_err(|e| format!("{motion_name}: {e}"))?;
    let time = &samples.time;
    let lowest = rows.iter().zip(time).map(|(r, t)| (r.frequencies[0], *t)).fold((f64::INFINITY, 0.0), |a, b| {
        if b.0 < a.0 {
            b
        } else {
            a
        }
    });
    writeln!(out, "  over the {motion_name} motion (the elastic FMU's integrator, default tolerance):").unwrap();
    writeln!(out, "    lowest natural frequency: {:.2} Hz (t = {})", lowest.0, psu6_model::display_time(lowest.1))
        .unwrap();
    let peak = |range: std::ops::Range<usize>| {
        rows.iter()
            .zip(time)
            .flat_map(|(r, t)| range.clone().map(move |k| (r.pose_error[k].abs(), k, *t)))
            .fold((0.0, 0, 0.0), |a, b| if b.0 > a.0 { b } else { a })
    };
    let axes = ["x", "y", "z", "roll", "pitch", "yaw"];
    let (translation, rotation) = (peak(0..3), peak(3..6));
    writeln!(
        out,
        "    peak pose error: {:.3} µm ({}, t = {}), {:.3} µrad ({}, t = {})",
        translation.0 * 1e6,
        axes[translation.1],
        psu6_model::display_time(translation.2),
        rotation.0 * 1e6,
        axes[rotation.1],
        psu6_model::display_time(rotation.2)
    )
    .unwrap();
    writeln!(out, "    slider  peak |F − F_rigid| (N)  at t").unwrap();
    for i in 0..6 {
        let (ripple, t) = rows
            .iter()
            .zip(time)
            .map(|(r, t)| ((r.forces[i] - r.rigid.forces[i]).abs(), *t))
            .fold((0.0, 0.0), |a, b| if b.0 > a.0 { b } else { a });
        writeln!(out, "    {:>6}  {ripple:>22.4}  {}", i + 1, psu6_model::display_time(t)).unwrap();
    }
    Ok(())
}
