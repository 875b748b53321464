//! The signals of a model, one table per model: what each value is called (users script, plot
//! and read CSV files by these names), what it is, its unit and its place.
//!
//! A table is a list of groups (the pose, one value per chain, a single value); a signal's
//! index is its place in the expanded table, counted from 0. The generated code, the FMU (as
//! value references), the modelDescription, the CSV files and the tests all read the order and
//! the names from here, so a new model is a new table.

use std::ops::Range;

/// What a signal is to its model.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// The independent variable.
    Time,
    Input,
    Output,
    /// Fixed for a run; settable before it starts.
    Parameter,
    /// A continuous state of the model (or a state's derivative, which `derivative_of` names).
    State,
    /// Computed and readable, neither an input nor an output (a state derivative).
    Local,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Real,
    Boolean,
}

/// The physical quantity of a signal, which fixes its SI unit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    Time,
    Length,
    Velocity,
    Acceleration,
    Angle,
    AngularVelocity,
    AngularAcceleration,
    Force,
    Torque,
    Mass,
    Inertia,
    Frequency,
    Stiffness,
    Damping,
    Dimensionless,
}

/// An SI unit: its name, base-unit exponents (kg, m, s, rad) and an optional degree-based
/// display unit (factor 180/π).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Unit {
    pub name: &'static str,
    pub kg: i32,
    pub m: i32,
    pub s: i32,
    pub rad: i32,
    pub display: Option<&'static str>,
}

/// Degrees per radian, for the `deg` display units.
pub const DEGREES_PER_RADIAN: f64 = 180.0 / std::f64::consts::PI;

impl Quantity {
    /// Every quantity that has a unit.
    pub const WITH_UNITS: [Quantity; 14] = [
        Quantity::Time,
        Quantity::Length,
        Quantity::Velocity,
        Quantity::Acceleration,
        Quantity::Angle,
        Quantity::AngularVelocity,
        Quantity::AngularAcceleration,
        Quantity::Force,
        Quantity::Torque,
        Quantity::Mass,
        Quantity::Inertia,
        Quantity::Frequency,
        Quantity::Stiffness,
        Quantity::Damping,
    ];

    /// The quantity's name (`AngularVelocity`), None for a pure number.
    pub fn name(self) -> Option<&'static str> {
        self.unit().map(|_| match self {
            Quantity::Time => "Time",
            Quantity::Length => "Length",
            Quantity::Velocity => "Velocity",
            Quantity::Acceleration => "Acceleration",
            Quantity::Angle => "Angle",
            Quantity::AngularVelocity => "AngularVelocity",
            Quantity::AngularAcceleration => "AngularAcceleration",
            Quantity::Force => "Force",
            Quantity::Torque => "Torque",
            Quantity::Mass => "Mass",
            Quantity::Inertia => "Inertia",
            Quantity::Frequency => "Frequency",
            Quantity::Stiffness => "TranslationalSpringConstant",
            Quantity::Damping => "TranslationalDampingConstant",
            Quantity::Dimensionless => unreachable!("has no unit"),
        })
    }

    pub fn unit(self) -> Option<Unit> {
        let unit = |name, kg, m, s, rad, display| Unit { name, kg, m, s, rad, display };
        Some(match self {
            Quantity::Time => unit("s", 0, 0, 1, 0, None),
            Quantity::Length => unit("m", 0, 1, 0, 0, None),
            Quantity::Velocity => unit("m/s", 0, 1, -1, 0, None),
            Quantity::Acceleration => unit("m/s2", 0, 1, -2, 0, None),
            Quantity::Angle => unit("rad", 0, 0, 0, 1, Some("deg")),
            Quantity::AngularVelocity => unit("rad/s", 0, 0, -1, 1, Some("deg/s")),
            Quantity::AngularAcceleration => unit("rad/s2", 0, 0, -2, 1, Some("deg/s2")),
            Quantity::Force => unit("N", 1, 1, -2, 0, None),
            Quantity::Torque => unit("N.m", 1, 2, -2, 0, None),
            Quantity::Mass => unit("kg", 1, 0, 0, 0, None),
            Quantity::Inertia => unit("kg.m2", 1, 2, 0, 0, None),
            Quantity::Frequency => unit("Hz", 0, 0, -1, 0, None),
            Quantity::Stiffness => unit("N/m", 1, 0, -2, 0, None),
            Quantity::Damping => unit("N.s/m", 1, 0, -1, 0, None),
            Quantity::Dimensionless => return None,
        })
    }

    /// The rotational counterpart of a translational quantity (for the pose's angles and the
    /// load's moments).
    const fn rotational(self) -> Quantity {
        match self {
            Quantity::Length => Quantity::Angle,
            Quantity::Velocity => Quantity::AngularVelocity,
            Quantity::Acceleration => Quantity::AngularAcceleration,
            Quantity::Force => Quantity::Torque,
            other => other,
        }
    }
}

/// The groups of every model's table, by what they hold.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Key {
    Time,
    Pose,
    PoseRate,
    PoseAcceleration,
    Load,
    SliderPosition,
    SliderVelocity,
    SliderAcceleration,
    SliderForce,
    JacobianCondition,
    Reachable,
    WithinStroke,
    Platform,
    MaxJacobianCondition,
    /// The elastic model's actual pose, its rate and acceleration (states and a derivative).
    ActualPose,
    ActualPoseRate,
    ActualPoseAcceleration,
    PoseError,
    StrutTension,
    NaturalFrequency,
    Spring,
    IntegratorTolerance,
}

/// Who the members of a group are.
#[derive(Clone, Copy, Debug)]
pub enum Members {
    One(&'static str),
    /// One per pose coordinate: x, y, z, roll, pitch, yaw between `prefix` and `suffix`
    /// (`pitch_dot`, `pose_error_x`); translations have the group's quantity, rotations its
    /// rotational counterpart.
    Pose {
        prefix: &'static str,
        suffix: &'static str,
    },
    /// Three forces then three moments, named `{prefix}{Fx,Fy,Fz,Mx,My,Mz}`.
    Wrench {
        prefix: &'static str,
    },
    /// One per chain, 1-based: `{prefix}{i}{suffix}` (`L3_dot`).
    Chains {
        prefix: &'static str,
        suffix: &'static str,
    },
    /// Each with its own name, quantity, description and smallest physical value.
    Listed(&'static [Listed]),
}

impl Members {
    pub const fn len(&self) -> usize {
        match self {
            Members::One(_) => 1,
            Members::Pose { .. } | Members::Wrench { .. } | Members::Chains { .. } => 6,
            Members::Listed(list) => list.len(),
        }
    }

    pub const fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A member of [`Members::Listed`].
#[derive(Clone, Copy, Debug)]
pub struct Listed {
    pub name: &'static str,
    pub quantity: Quantity,
    pub description: &'static str,
    /// The smallest physical value, where there is one.
    pub min: Option<f64>,
}

/// A run of signals that belong together.
#[derive(Clone, Copy, Debug)]
pub struct Group {
    pub key: Key,
    pub members: Members,
    pub role: Role,
    pub kind: Kind,
    pub quantity: Quantity,
    /// `{}` stands for the member: the pose axis's meaning or the chain number.
    pub description: &'static str,
    /// Outputs: the groups whose values they depend on (inputs, and parameters at initialization).
    pub depends_on: &'static [Key],
}

/// The pose coordinates: name and meaning.
pub const POSE_AXES: [(&str, &str); 6] = [
    ("x", "O0 displacement along Xb from home"),
    ("y", "O0 displacement along Yb from home"),
    ("z", "O0 displacement along Zb from home"),
    ("roll", "rotation about Xb (first)"),
    ("pitch", "rotation about Yb (second)"),
    ("yaw", "rotation about Zb (third)"),
];

const WRENCH_AXES: [(&str, &str); 6] = [
    ("Fx", "force at O0, platform x axis"),
    ("Fy", "force at O0, platform y axis"),
    ("Fz", "force at O0, platform z axis"),
    ("Mx", "moment about O0, platform x axis"),
    ("My", "moment about O0, platform y axis"),
    ("Mz", "moment about O0, platform z axis"),
];

/// One signal of an expanded table.
#[derive(Clone, Debug, PartialEq)]
pub struct Signal {
    pub index: usize,
    pub name: String,
    pub key: Key,
    /// Place within its group, from 0.
    pub member: usize,
    pub role: Role,
    pub kind: Kind,
    pub quantity: Quantity,
    pub description: String,
    pub depends_on: &'static [Key],
    pub min: Option<f64>,
}

/// A model's table.
#[derive(Clone, Copy, Debug)]
pub struct Table(pub &'static [Group]);

/// What code running a model needs of one signal, held per index so that a look-up by value
/// reference is one array access, not a search of the groups.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Access {
    pub key: Key,
    pub role: Role,
    pub kind: Kind,
}

impl Table {
    /// The indices of group `key`. Panics (at compile time in a `const`) if the table has none.
    /// Inlined so that a constant table and key fold to a constant range.
    #[inline(always)]
    pub const fn range(&self, key: Key) -> Range<usize> {
        let mut start = 0;
        let mut g = 0;
        while g < self.0.len() {
            let group = &self.0[g];
            if group.key as u8 == key as u8 {
                return start..start + group.members.len();
            }
            start += group.members.len();
            g += 1;
        }
        panic!("the table has no such group")
    }

    /// Every signal's [`Access`] by index; `N` is the table's length (checked at compile time
    /// in a `const`).
    pub const fn access<const N: usize>(&self) -> [Access; N] {
        assert!(N == self.len(), "N is the table's length");
        let mut access = [Access { key: Key::Time, role: Role::Time, kind: Kind::Real }; N];
        let (mut g, mut index) = (0, 0);
        while g < self.0.len() {
            let group = &self.0[g];
            let mut member = 0;
            while member < group.members.len() {
                access[index] = Access { key: group.key, role: group.role, kind: group.kind };
                index += 1;
                member += 1;
            }
            g += 1;
        }
        access
    }

    /// The index of a single-member group.
    pub const fn index(&self, key: Key) -> usize {
        let range = self.range(key);
        assert!(range.end == range.start + 1, "the group has several members");
        range.start
    }

    pub const fn len(&self) -> usize {
        let (mut total, mut g) = (0, 0);
        while g < self.0.len() {
            total += self.0[g].members.len();
            g += 1;
        }
        total
    }

    pub const fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The group of signal `index` and the member's place in it.
    pub fn locate(&self, index: usize) -> Option<(&'static Group, usize)> {
        let mut start = 0;
        for group in self.0 {
            let len = group.members.len();
            if index < start + len {
                return Some((group, index - start));
            }
            start += len;
        }
        None
    }

    /// Signal `index`'s name.
    pub fn name(&self, index: usize) -> Option<String> {
        self.locate(index).map(|(group, member)| member_name(group, member))
    }

    /// Every signal, in index order.
    pub fn signals(&self) -> Vec<Signal> {
        (0..self.len()).map(|index| self.signal(index).expect("in range")).collect()
    }

    pub fn signal(&self, index: usize) -> Option<Signal> {
        let (group, member) = self.locate(index)?;
        let rotational = member >= 3;
        let min = match group.members {
            Members::Listed(list) => list[member].min,
            _ => None,
        };
        let (quantity, meaning) = match group.members {
            Members::Pose { .. } | Members::Wrench { .. } if rotational => {
                (group.quantity.rotational(), axis_meaning(group, member))
            }
            Members::Pose { .. } | Members::Wrench { .. } => (group.quantity, axis_meaning(group, member)),
            Members::Chains { .. } => (group.quantity, (member + 1).to_string()),
            Members::Listed(list) => (list[member].quantity, list[member].description.to_string()),
            Members::One(_) => (group.quantity, String::new()),
        };
        Some(Signal {
            index,
            name: member_name(group, member),
            key: group.key,
            member,
            role: group.role,
            kind: group.kind,
            quantity,
            description: group.description.replace("{}", &meaning),
            depends_on: group.depends_on,
            min,
        })
    }

    /// The names of group `key`, in order.
    pub fn names(&self, key: Key) -> Vec<String> {
        self.range(key).map(|i| self.name(i).expect("in range")).collect()
    }

    /// Group `key` out of `values`, an array indexed by signal.
    #[inline(always)]
    pub fn read<const N: usize>(&self, values: &[f64], key: Key) -> [f64; N] {
        values[self.range(key)].try_into().expect("N is the group's size")
    }

    /// Writes group `key` into `values`, an array indexed by signal.
    #[inline(always)]
    pub fn write(&self, values: &mut [f64], key: Key, group: &[f64]) {
        values[self.range(key)].copy_from_slice(group);
    }

    /// The name and value of the first non-finite value of `groups` (each a group's values in
    /// member order), for messages about overflowing results. Inlined, so that the usual case,
    /// everything finite, costs the check alone in a co-simulation step: no call, no search.
    #[inline]
    pub fn first_non_finite(&self, groups: &[(Key, &[f64])]) -> Option<(String, f64)> {
        if groups.iter().fold(true, |finite, (_, values)| finite & all_finite(values)) {
            return None;
        }
        self.name_first_non_finite(groups)
    }

    #[cold]
    fn name_first_non_finite(&self, groups: &[(Key, &[f64])]) -> Option<(String, f64)> {
        groups.iter().find_map(|&(key, values)| {
            let k = values.iter().position(|v| !v.is_finite())?;
            Some((self.name(self.range(key).start + k).expect("a member of the group"), values[k]))
        })
    }

    /// The index of the signal called `name`.
    pub fn find(&self, name: &str) -> Option<usize> {
        (0..self.len()).find(|&i| self.name(i).as_deref() == Some(name))
    }
}

/// v − v: 0 for a finite v, NaN for ±∞ and NaN.
#[inline(always)]
#[allow(clippy::eq_op)] // the point: not 0 for ∞ and NaN
fn zero_if_finite(v: f64) -> f64 {
    v - v
}

/// Whether every value is finite: one pass without an early exit, so that it vectorizes.
/// v − v is 0 exactly when v is finite (∞ − ∞ and NaN − NaN are NaN): floating-point
/// operations, four lanes wide with AVX, where `is_finite` compares bits as integers, two wide.
#[inline(always)]
pub fn all_finite(values: &[f64]) -> bool {
    values.iter().fold(true, |finite, &v| finite & (zero_if_finite(v) == 0.0))
}

/// [`all_finite`] for a long run of values: the sums of v − v (0 or NaN) in four lanes, then
/// one check of the four, where comparing each value packs the comparisons' results.
#[inline(always)]
pub fn all_finite_summed(values: &[f64]) -> bool {
    let chunks = values.chunks_exact(4);
    let rest = all_finite(chunks.remainder());
    let mut sums = [0.0; 4];
    for chunk in chunks {
        for (sum, &v) in sums.iter_mut().zip(chunk) {
            *sum += zero_if_finite(v);
        }
    }
    rest & all_finite(&sums)
}

/// Whether every value of equally long `arrays` is finite: member by member, the sum over the
/// arrays of v − v, then one check of those sums (see [`all_finite_summed`]).
#[inline(always)]
pub fn all_finite_arrays<const M: usize, const N: usize>(arrays: &[&[f64; M]; N]) -> bool {
    let mut sums = [0.0; M];
    for array in arrays {
        for (sum, &v) in sums.iter_mut().zip(array.iter()) {
            *sum += zero_if_finite(v);
        }
    }
    all_finite(&sums)
}

fn axis_meaning(group: &Group, member: usize) -> String {
    match group.members {
        Members::Pose { .. } => POSE_AXES[member].1.to_string(),
        _ => WRENCH_AXES[member].1.to_string(),
    }
}

fn member_name(group: &Group, member: usize) -> String {
    match group.members {
        Members::One(name) => name.to_string(),
        Members::Pose { prefix, suffix } => format!("{prefix}{}{suffix}", POSE_AXES[member].0),
        Members::Wrench { prefix } => format!("{prefix}{}", WRENCH_AXES[member].0),
        Members::Chains { prefix, suffix } => format!("{prefix}{}{suffix}", member + 1),
        Members::Listed(list) => list[member].name.to_string(),
    }
}

/// A value that must be positive: 0 is its (exclusive) bound, declared as the minimum.
const fn positive(name: &'static str, quantity: Quantity, description: &'static str) -> Listed {
    Listed { name, quantity, description, min: Some(0.0) }
}

const fn real(name: &'static str, quantity: Quantity, description: &'static str) -> Listed {
    Listed { name, quantity, description, min: None }
}

const fn group(
    key: Key,
    members: Members,
    role: Role,
    quantity: Quantity,
    description: &'static str,
    depends_on: &'static [Key],
) -> Group {
    Group { key, members, role, kind: Kind::Real, quantity, description, depends_on }
}

/// The slider forces, depending on `depends_on`: the same signals in every model.
const fn slider_force_group(depends_on: &'static [Key]) -> Group {
    group(
        Key::SliderForce,
        Members::Chains { prefix: "F", suffix: "" },
        Role::Output,
        Quantity::Force,
        "actuator force on slider {} along its rail direction",
        depends_on,
    )
}

/// `within_stroke`: the same signal in every model.
const WITHIN_STROKE_GROUP: Group = Group {
    key: Key::WithinStroke,
    members: Members::One("within_stroke"),
    role: Role::Output,
    kind: Kind::Boolean,
    quantity: Quantity::Dimensionless,
    description: "false while a slider is outside the stroke of its geometry file (logged once per excursion)",
    depends_on: &[Key::Pose],
};

/// The rigid model: inputs the platform's pose, rates, accelerations and the load; outputs the
/// slider motion and driving forces; parameters the platform's inertial values.
pub mod rigid {
    use super::{
        group, positive, real, slider_force_group, Group, Key, Kind, Listed, Members, Quantity, Role, Table,
        WITHIN_STROKE_GROUP,
    };

    const MOTION: &[Key] = &[Key::Pose, Key::PoseRate, Key::PoseAcceleration];
    const EVERYTHING: &[Key] =
        &[Key::Pose, Key::PoseRate, Key::PoseAcceleration, Key::Load, Key::Platform, Key::MaxJacobianCondition];

    /// In [`crate::PlatformInertia::values`] order.
    pub const PLATFORM: &[Listed] = &[
        positive("platform_mass", Quantity::Mass, "mass of platform + aircraft model"),
        real("platform_com_x", Quantity::Length, "CoM from O0, platform x axis"),
        real("platform_com_y", Quantity::Length, "CoM from O0, platform y axis"),
        real("platform_com_z", Quantity::Length, "CoM from O0, platform z axis"),
        positive("platform_Ixx", Quantity::Inertia, "inertia about the CoM, platform axes"),
        positive("platform_Iyy", Quantity::Inertia, "inertia about the CoM, platform axes"),
        positive("platform_Izz", Quantity::Inertia, "inertia about the CoM, platform axes"),
        real("platform_Ixy", Quantity::Inertia, "product of inertia about the CoM, platform axes"),
        real("platform_Ixz", Quantity::Inertia, "product of inertia about the CoM, platform axes"),
        real("platform_Iyz", Quantity::Inertia, "product of inertia about the CoM, platform axes"),
    ];

    pub const TIME_GROUP: Group =
        group(Key::Time, Members::One("time"), Role::Time, Quantity::Time, "simulation time", &[]);
    pub const POSE_GROUP: Group =
        group(Key::Pose, Members::Pose { prefix: "", suffix: "" }, Role::Input, Quantity::Length, "pose: {}", &[]);
    pub const POSE_RATE_GROUP: Group = group(
        Key::PoseRate,
        Members::Pose { prefix: "", suffix: "_dot" },
        Role::Input,
        Quantity::Velocity,
        "rate of {}",
        &[],
    );
    pub const POSE_ACCELERATION_GROUP: Group = group(
        Key::PoseAcceleration,
        Members::Pose { prefix: "", suffix: "_ddot" },
        Role::Input,
        Quantity::Acceleration,
        "acceleration of {}",
        &[],
    );
    pub const LOAD_GROUP: Group = group(
        Key::Load,
        Members::Wrench { prefix: "load_" },
        Role::Input,
        Quantity::Force,
        "aerodynamic load on the model: {}",
        &[],
    );
    pub const PLATFORM_GROUP: Group =
        group(Key::Platform, Members::Listed(PLATFORM), Role::Parameter, Quantity::Mass, "{}", &[]);

    pub const TABLE: Table = Table(&[
        TIME_GROUP,
        POSE_GROUP,
        POSE_RATE_GROUP,
        POSE_ACCELERATION_GROUP,
        LOAD_GROUP,
        group(
            Key::SliderPosition,
            Members::Chains { prefix: "L", suffix: "" },
            Role::Output,
            Quantity::Length,
            "slider {} position along its rail",
            &[Key::Pose],
        ),
        group(
            Key::SliderVelocity,
            Members::Chains { prefix: "L", suffix: "_dot" },
            Role::Output,
            Quantity::Velocity,
            "slider {} velocity",
            &[Key::Pose, Key::PoseRate],
        ),
        group(
            Key::SliderAcceleration,
            Members::Chains { prefix: "L", suffix: "_ddot" },
            Role::Output,
            Quantity::Acceleration,
            "slider {} acceleration",
            MOTION,
        ),
        slider_force_group(EVERYTHING),
        group(
            Key::JacobianCondition,
            Members::One("jacobian_condition"),
            Role::Output,
            Quantity::Dimensionless,
            "2-norm condition number of the Jacobian J (ṡ = J·q̇)",
            &[Key::Pose],
        ),
        Group {
            key: Key::Reachable,
            members: Members::One("reachable"),
            role: Role::Output,
            kind: Kind::Boolean,
            quantity: Quantity::Dimensionless,
            description:
                "false when the inputs have no valid solution; the Real outputs then hold their last valid values",
            depends_on: EVERYTHING,
        },
        WITHIN_STROKE_GROUP,
        PLATFORM_GROUP,
        group(
            Key::MaxJacobianCondition,
            Members::Listed(MAX_CONDITION),
            Role::Parameter,
            Quantity::Dimensionless,
            "{}",
            &[],
        ),
    ]);

    const MAX_CONDITION: &[Listed] = &[Listed {
        name: "max_jacobian_condition",
        quantity: Quantity::Dimensionless,
        description: "largest Jacobian condition number accepted: beyond it the pose counts as singular (Warning, reachable false)",
        min: Some(1.0),
    }];

    pub const TIME: usize = TABLE.index(Key::Time);
    pub const INPUTS: std::ops::Range<usize> = TABLE.range(Key::Pose).start..TABLE.range(Key::Load).end;
    pub const REACHABLE: usize = TABLE.index(Key::Reachable);
    pub const WITHIN_STROKE: usize = TABLE.index(Key::WithinStroke);
    pub const PLATFORM_PARAMETERS: std::ops::Range<usize> = TABLE.range(Key::Platform);
    pub const MAX_JACOBIAN_CONDITION: usize = TABLE.index(Key::MaxJacobianCondition);
    pub const JACOBIAN_CONDITION: usize = TABLE.index(Key::JacobianCondition);
    pub const SIGNALS: usize = TABLE.len();

    /// The number of inputs.
    pub const INPUT_COUNT: usize = INPUTS.end - INPUTS.start;

    /// The motion and load that the 24 inputs (in table order) describe.
    pub fn motion_and_load(inputs: &[f64; INPUT_COUNT]) -> (crate::Motion, crate::Wrench) {
        let group = |key: Key| -> [f64; 6] {
            let range = TABLE.range(key);
            inputs[range.start - INPUTS.start..range.end - INPUTS.start].try_into().expect("six")
        };
        let motion = crate::Motion {
            q: group(Key::Pose).into(),
            qd: group(Key::PoseRate).into(),
            qdd: group(Key::PoseAcceleration).into(),
        };
        (motion, crate::Wrench::from_values(&group(Key::Load)))
    }

    /// The 24 inputs (in table order) of a motion and load.
    pub fn inputs(motion: &crate::Motion, load: &crate::Wrench) -> [f64; INPUT_COUNT] {
        let mut inputs = [0.0; INPUT_COUNT];
        let groups = [
            (Key::Pose, motion.q.into()),
            (Key::PoseRate, motion.qd.into()),
            (Key::PoseAcceleration, motion.qdd.into()),
            (Key::Load, load.values()),
        ];
        for (key, values) in groups {
            let range = TABLE.range(key);
            let values: [f64; 6] = values;
            inputs[range.start - INPUTS.start..range.end - INPUTS.start].copy_from_slice(&values);
        }
        inputs
    }

    /// What a motion CSV holds, in order: time, the motion inputs, the slider outputs.
    pub const CSV_GROUPS: [Key; 8] = [
        Key::Time,
        Key::Pose,
        Key::PoseRate,
        Key::PoseAcceleration,
        Key::SliderPosition,
        Key::SliderVelocity,
        Key::SliderAcceleration,
        Key::SliderForce,
    ];

    /// The column names of [`CSV_GROUPS`].
    pub fn csv_columns() -> Vec<String> {
        CSV_GROUPS.iter().flat_map(|&key| TABLE.names(key)).collect()
    }
}

/// The elastic-strut model: the rigid model's inputs as the commanded motion; states the actual
/// pose and its rate; outputs the slider forces, the commanded slider positions, the pose
/// error, the strut tensions and the natural frequencies.
pub mod elastic {
    use super::{
        group, positive, rigid, slider_force_group, Group, Key, Kind, Listed, Members, Quantity, Role, Table,
        WITHIN_STROKE_GROUP,
    };

    const STATE: &[Key] = &[Key::ActualPose, Key::ActualPoseRate];
    const EVERYTHING: &[Key] = &[
        Key::Pose,
        Key::PoseRate,
        Key::PoseAcceleration,
        Key::Load,
        Key::ActualPose,
        Key::ActualPoseRate,
        Key::Platform,
        Key::Spring,
    ];

    pub const SPRING: &[Listed] = &[
        positive("strut_stiffness", Quantity::Stiffness, "axial stiffness k = E·A/l0 of each strut"),
        Listed {
            name: "strut_damping",
            quantity: Quantity::Damping,
            description: "axial damping c of each strut (Rayleigh, D = ½·c·Σl̇²)",
            min: Some(0.0),
        },
    ];

    const TOLERANCE: &[Listed] = &[Listed {
        name: "integrator_tolerance",
        quantity: Quantity::Dimensionless,
        description: "relative tolerance of the co-simulation integrator (embedded Runge–Kutta 6(5))",
        min: Some(0.0),
    }];

    pub const TABLE: Table = Table(&[
        rigid::TIME_GROUP,
        rigid::POSE_GROUP,
        rigid::POSE_RATE_GROUP,
        rigid::POSE_ACCELERATION_GROUP,
        rigid::LOAD_GROUP,
        group(
            Key::SliderPosition,
            Members::Chains { prefix: "L", suffix: "" },
            Role::Output,
            Quantity::Length,
            "commanded slider {} position along its rail (rigid inverse kinematics of the commanded pose)",
            &[Key::Pose],
        ),
        slider_force_group(EVERYTHING),
        group(
            Key::PoseError,
            Members::Pose { prefix: "pose_error_", suffix: "" },
            Role::Output,
            Quantity::Length,
            "actual − commanded pose: {}",
            &[Key::Pose, Key::ActualPose],
        ),
        group(
            Key::StrutTension,
            Members::Chains { prefix: "N", suffix: "" },
            Role::Output,
            Quantity::Force,
            "axial tension of strut {} (positive when stretched)",
            &[Key::Pose, Key::PoseRate, Key::ActualPose, Key::ActualPoseRate, Key::Spring],
        ),
        group(
            Key::NaturalFrequency,
            Members::Chains { prefix: "natural_frequency_", suffix: "" },
            Role::Output,
            Quantity::Frequency,
            "natural frequency {} (ascending) of the struts' stiffness against the rig's mass matrix at the current state",
            &[Key::Pose, Key::ActualPose, Key::Platform, Key::Spring],
        ),
        Group {
            key: Key::Reachable,
            members: Members::One("reachable"),
            role: Role::Output,
            kind: Kind::Boolean,
            quantity: Quantity::Dimensionless,
            description:
                "false when the inputs or the state have no valid solution; the Real outputs then hold their last valid values",
            depends_on: EVERYTHING,
        },
        WITHIN_STROKE_GROUP,
        group(
            Key::ActualPose,
            Members::Pose { prefix: "actual_", suffix: "" },
            Role::State,
            Quantity::Length,
            "actual pose of the elastic platform: {}",
            &[],
        ),
        group(
            Key::ActualPoseRate,
            Members::Pose { prefix: "actual_", suffix: "_dot" },
            Role::State,
            Quantity::Velocity,
            "rate of the actual {}",
            &[],
        ),
        group(
            Key::ActualPoseAcceleration,
            Members::Pose { prefix: "actual_", suffix: "_ddot" },
            Role::Local,
            Quantity::Acceleration,
            "acceleration of the actual {}",
            EVERYTHING,
        ),
        rigid::PLATFORM_GROUP,
        group(Key::Spring, Members::Listed(SPRING), Role::Parameter, Quantity::Stiffness, "{}", &[]),
        group(
            Key::IntegratorTolerance,
            Members::Listed(TOLERANCE),
            Role::Parameter,
            Quantity::Dimensionless,
            "{}",
            &[],
        ),
    ]);

    /// The group whose members are the derivatives of `key`'s members.
    pub const fn derivative(key: Key) -> Option<Key> {
        match key {
            Key::ActualPose => Some(Key::ActualPoseRate),
            Key::ActualPoseRate => Some(Key::ActualPoseAcceleration),
            _ => None,
        }
    }

    pub const TIME: usize = TABLE.index(Key::Time);
    pub const INPUTS: std::ops::Range<usize> = TABLE.range(Key::Pose).start..TABLE.range(Key::Load).end;
    pub const REACHABLE: usize = TABLE.index(Key::Reachable);
    pub const WITHIN_STROKE: usize = TABLE.index(Key::WithinStroke);
    pub const PLATFORM_PARAMETERS: std::ops::Range<usize> = TABLE.range(Key::Platform);
    pub const SPRING_PARAMETERS: std::ops::Range<usize> = TABLE.range(Key::Spring);
    pub const INTEGRATOR_TOLERANCE: usize = TABLE.index(Key::IntegratorTolerance);
    pub const STATES: std::ops::Range<usize> = TABLE.range(Key::ActualPose).start..TABLE.range(Key::ActualPoseRate).end;
    pub const SIGNALS: usize = TABLE.len();
    const _: () = assert!(STATE.len() == 2);

    /// What an elastic CSV holds after the rigid columns.
    pub const CSV_GROUPS: [Key; 5] =
        [Key::SliderForce, Key::PoseError, Key::StrutTension, Key::NaturalFrequency, Key::ActualPose];
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rigid_table_has_the_fmus_names_in_order() {
        let t = rigid::TABLE;
        let names: Vec<String> = t.signals().into_iter().map(|s| s.name).collect();
        assert_eq!(names.len(), 63);
        assert_eq!(&names[..8], ["time", "x", "y", "z", "roll", "pitch", "yaw", "x_dot"]);
        assert_eq!(names[19], "load_Fx");
        assert_eq!(names[24], "load_Mz");
        assert_eq!(names[t.range(Key::SliderPosition).start], "L1");
        assert_eq!(names[31], "L1_dot");
        assert_eq!(names[t.range(Key::SliderForce).start + 5], "F6");
        assert_eq!(names[rigid::REACHABLE], "reachable");
        assert_eq!(names[rigid::WITHIN_STROKE], "within_stroke");
        assert_eq!(names[61], "platform_Iyz");
        assert_eq!(t.find("pitch_ddot"), Some(17));
        assert_eq!(names[62], "max_jacobian_condition");
        assert_eq!(t.name(63), None);
    }

    #[test]
    fn the_finiteness_checks_are_is_finite_for_every_value() {
        let finite = [0.0, -0.0, 1.0, -f64::MAX, f64::MAX, f64::MIN_POSITIVE, 5e-324, -5e-324];
        let not = [f64::INFINITY, f64::NEG_INFINITY, f64::NAN, -f64::NAN];
        for length in 0..=25 {
            assert!(all_finite(&vec![f64::MAX; length]) && all_finite_summed(&vec![-f64::MAX; length]));
            for position in 0..length {
                for (value, expected) in finite.iter().map(|&v| (v, true)).chain(not.iter().map(|&v| (v, false))) {
                    let mut values = vec![f64::MAX; length];
                    values[position] = value;
                    assert_eq!(all_finite(&values), expected, "{value} at {position} of {length}");
                    assert_eq!(all_finite_summed(&values), expected, "summed: {value} at {position} of {length}");
                }
            }
        }
        let ones = [1.0; 6];
        for array in 0..4 {
            for member in 0..6 {
                for (value, expected) in finite.iter().map(|&v| (v, true)).chain(not.iter().map(|&v| (v, false))) {
                    let mut changed = [f64::MAX; 6];
                    changed[member] = value;
                    let mut arrays = [&ones; 4];
                    arrays[array] = &changed;
                    assert_eq!(all_finite_arrays(&arrays), expected, "{value} at {member} of array {array}");
                }
            }
        }
    }

    #[test]
    fn the_elastic_table_shares_the_rigid_inputs() {
        let (e, r) = (elastic::TABLE, rigid::TABLE);
        for index in rigid::INPUTS.start - 1..rigid::INPUTS.end {
            assert_eq!(e.signal(index), r.signal(index));
        }
        assert_eq!(e.name(e.range(Key::PoseError).start + 4).unwrap(), "pose_error_pitch");
        assert_eq!(e.signal(e.find("pose_error_pitch").unwrap()).unwrap().quantity, Quantity::Angle);
        assert_eq!(e.name(elastic::STATES.start).unwrap(), "actual_x");
        assert_eq!(e.name(elastic::STATES.end - 1).unwrap(), "actual_yaw_dot");
        assert_eq!(e.name(e.range(Key::NaturalFrequency).end - 1).unwrap(), "natural_frequency_6");
        assert_eq!(e.names(Key::Spring), ["strut_stiffness", "strut_damping"]);
        assert_eq!(e.name(elastic::SIGNALS - 1).unwrap(), "integrator_tolerance");
        let names: std::collections::HashSet<String> = e.signals().into_iter().map(|s| s.name).collect();
        assert_eq!(names.len(), elastic::SIGNALS, "names are unique");
        // Both models' inputs are the same range.
        let inputs: Vec<usize> = e.signals().iter().filter(|s| s.role == Role::Input).map(|s| s.index).collect();
        assert_eq!(inputs, rigid::INPUTS.collect::<Vec<_>>());
        assert_eq!(elastic::INPUTS, rigid::INPUTS);
    }

    #[test]
    fn quantities_and_descriptions_follow_the_member() {
        let t = rigid::TABLE;
        let pitch_rate = t.signal(t.find("pitch_dot").unwrap()).unwrap();
        assert_eq!(pitch_rate.quantity, Quantity::AngularVelocity);
        assert_eq!(pitch_rate.description, "rate of rotation about Yb (second)");
        let moment = t.signal(t.find("load_My").unwrap()).unwrap();
        assert_eq!(moment.quantity, Quantity::Torque);
        assert_eq!(t.signal(t.find("L3_dot").unwrap()).unwrap().description, "slider 3 velocity");
        assert_eq!(t.signal(t.find("platform_Ixy").unwrap()).unwrap().quantity, Quantity::Inertia);
        assert_eq!(t.signal(rigid::REACHABLE).unwrap().kind, Kind::Boolean);
        let inputs: Vec<usize> = t.signals().iter().filter(|s| s.role == Role::Input).map(|s| s.index).collect();
        assert_eq!(inputs, rigid::INPUTS.collect::<Vec<_>>());
    }
}
