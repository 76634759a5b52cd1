//! The FMU's variables and their value references, in the order of modelDescription.xml
//! (`python/uamgpr/firmware/fmu.py` writes the same table: a variable's index there is its
//! value reference + 1). Every Real has its own value reference and the one Integer,
//! `status`, the next one, so a reference names one variable whatever its type.

use uam_ffi::{UAMGPR_NUM_ROTORS, UamgprOutput};

/// What a variable is to the master.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    /// Set before `fmi2ExitInitializationMode` (`variability="fixed"`).
    Parameter,
    /// Set before each `fmi2DoStep`.
    Input,
    /// Computed by `fmi2DoStep`.
    Output,
}

/// One scalar variable or a vector of them (`name[1]` … `name[len]`).
#[derive(Debug, Clone, Copy)]
pub struct Group {
    /// The name (a vector's elements are `name[1]` …).
    pub name: &'static str,
    /// Value reference of the first element.
    pub first: u32,
    /// Number of elements (1: a scalar, named without an index).
    pub len: u32,
    /// Parameter, input or output.
    pub causality: Causality,
    /// An Integer (else a Real).
    pub integer: bool,
}

const fn group(name: &'static str, first: u32, len: u32, causality: Causality) -> Group {
    Group {
        name,
        first,
        len,
        causality,
        integer: false,
    }
}

/// Value reference of `dt`, the control period (s).
pub const VR_DT: u32 = 0;
/// First value reference of the inputs (`euler[1]`).
pub const VR_FIRST_INPUT: u32 = 1;
/// Value reference of `rotor_health[1]`.
pub const VR_HEALTH: u32 = 13;
/// First value reference of the outputs (`throttle[1]`).
pub const VR_FIRST_OUTPUT: u32 = 21;
/// Value reference of `status`, the one Integer.
pub const VR_STATUS: u32 = 42;
/// Number of Real inputs (measured Euler angles, rates, velocity, command, health).
pub const NUM_INPUTS: usize = 20;

/// Every variable, in value-reference order.
pub const GROUPS: [Group; 13] = [
    group("dt", VR_DT, 1, Causality::Parameter),
    group("euler", 1, 3, Causality::Input),
    group("rates", 4, 3, Causality::Input),
    group("velocity", 7, 3, Causality::Input),
    group("command", 10, 3, Causality::Input),
    group(
        "rotor_health",
        VR_HEALTH,
        UAMGPR_NUM_ROTORS as u32,
        Causality::Input,
    ),
    group(
        "throttle",
        VR_FIRST_OUTPUT,
        UAMGPR_NUM_ROTORS as u32,
        Causality::Output,
    ),
    group("estimate", 29, 3, Causality::Output),
    group("estimate_variance", 32, 3, Causality::Output),
    group("rate_command", 35, 3, Causality::Output),
    group("moment_command", 38, 3, Causality::Output),
    group("thrust_command", 41, 1, Causality::Output),
    Group {
        name: "status",
        first: VR_STATUS,
        len: 1,
        causality: Causality::Output,
        integer: true,
    },
];

/// The group of value reference `vr` and the element's 0-based index in it.
pub fn lookup(vr: u32) -> Option<(&'static Group, usize)> {
    GROUPS
        .iter()
        .find(|g| vr >= g.first && vr < g.first + g.len)
        .map(|g| (g, (vr - g.first) as usize))
}

/// The name of value reference `vr` (`"rates[2]"`, `"dt"`), None for an unknown one.
pub fn name(vr: u32) -> Option<String> {
    lookup(vr).map(|(g, i)| {
        if g.len == 1 {
            g.name.to_string()
        } else {
            format!("{}[{}]", g.name, i + 1)
        }
    })
}

/// What the Real value references are, for a message about an unknown one.
pub const REAL_RANGE: &str =
    "the Reals are 0 (dt), 1-20 (the inputs) and 21-41 (the outputs); 42 (status) is the Integer";

/// The value of output `vr` (a Real output) in `out`.
pub fn output_value(out: &UamgprOutput, vr: u32) -> Option<f64> {
    let (g, i) = lookup(vr)?;
    match g.name {
        "throttle" => out.throttle.get(i).copied(),
        "estimate" => out.estimate.get(i).copied(),
        "estimate_variance" => out.estimate_variance.get(i).copied(),
        "rate_command" => out.rate_command.get(i).copied(),
        "moment_command" => out.moment_command.get(i).copied(),
        "thrust_command" => Some(out.thrust_command),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_is_contiguous_and_named() {
        let mut next = 0;
        for g in &GROUPS {
            assert_eq!(g.first, next, "{}", g.name);
            next += g.len;
        }
        assert_eq!(next, VR_STATUS + 1);
        assert_eq!(name(5).as_deref(), Some("rates[2]"));
        assert_eq!(name(0).as_deref(), Some("dt"));
        assert_eq!(name(20).as_deref(), Some("rotor_health[8]"));
        assert_eq!(name(41).as_deref(), Some("thrust_command"));
        assert_eq!(name(43), None);
        let inputs: u32 = GROUPS
            .iter()
            .filter(|g| g.causality == Causality::Input)
            .map(|g| g.len)
            .sum();
        assert_eq!(inputs as usize, NUM_INPUTS);
    }
}
