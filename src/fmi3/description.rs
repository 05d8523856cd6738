//! The FMI 3.0 model description, built from the model's one declaration with fmi-export's
//! [`VariableBuilder`] and serialised with fmi-schema (through fmi-export's
//! `Model::build_toplevel_metadata`, which puts `time` at value reference 0).

use fmi::schema::fmi3 as schema;
use fmi::schema::utils::AttrList;
use fmi_export::fmi3::{Model as ExportModel, VariableBuilder};

use super::adapter::Fmi3Model;
use super::LOG_CATEGORIES;
use crate::fmi2::description::fnv128;
use crate::fmi2::{Causality, Initial, Model, VarType, Variability, Variable};

/// The FMI 3.0 value reference of the FMI 2.0 variable `vr`: one more, since fmi-export's
/// metadata gives 0 to `time`.
pub const fn vr3(vr2: u32) -> u32 {
    vr2 + 1
}

fn causality(c: Causality) -> schema::Causality {
    match c {
        Causality::Parameter => schema::Causality::Parameter,
        Causality::CalculatedParameter => schema::Causality::CalculatedParameter,
        Causality::Input => schema::Causality::Input,
        Causality::Output => schema::Causality::Output,
        Causality::Local => schema::Causality::Local,
    }
}

fn variability(v: Variability) -> schema::Variability {
    match v {
        Variability::Constant => schema::Variability::Constant,
        Variability::Fixed => schema::Variability::Fixed,
        Variability::Tunable => schema::Variability::Tunable,
        Variability::Discrete => schema::Variability::Discrete,
        Variability::Continuous => schema::Variability::Continuous,
    }
}

fn initial(i: Initial) -> schema::Initial {
    match i {
        Initial::Exact => schema::Initial::Exact,
        Initial::Approx => schema::Initial::Approx,
        Initial::Calculated => schema::Initial::Calculated,
    }
}

/// fmi-schema's Float64 variable has no `unit` attribute, so a unit comes through a declared
/// type of that name (`<Float64Type name="m" unit="m"/>`), which FMI 3.0 allows just as well.
fn declared_type(v: &Variable) -> Option<String> {
    v.unit.map(|u| format!("Real.{u}"))
}

/// The FMI 3.0 form of one declared variable, at value reference `vr`.
fn scalar(vr: u32, v: &Variable) -> schema::Variable {
    macro_rules! common {
        ($b:expr) => {{
            let mut b = $b.with_description(v.description).with_causality(causality(v.causality)).with_variability(variability(v.variability));
            if let Some(i) = v.initial.filter(|_| v.causality != Causality::Input) {
                b = b.with_initial(initial(i));
            }
            b
        }};
    }
    match v.ty {
        VarType::Real => {
            let mut b = common!(VariableBuilder::<f64>::new(v.name, vr));
            if v.has_start() {
                b = b.with_start(v.start);
            }
            let mut var = b.finish();
            // fmi-export's builder drops min and max for floats; set them on the schema type.
            var.min = v.min;
            var.max = v.max;
            var.declared_type = declared_type(v);
            schema::Variable::Float64(var)
        }
        VarType::Integer => {
            let mut b = common!(VariableBuilder::<i32>::new(v.name, vr));
            if v.has_start() {
                b = b.with_start(v.start as i32);
            }
            let mut var = b.finish();
            var.min = v.min.map(|m| m as i32);
            var.max = v.max.map(|m| m as i32);
            schema::Variable::Int32(var)
        }
        VarType::Boolean => {
            let mut b = common!(VariableBuilder::<bool>::new(v.name, vr));
            if v.has_start() {
                b = b.with_start(v.start != 0.0);
            }
            schema::Variable::Boolean(b.finish())
        }
    }
}

fn unknown(vr: u32, deps: Option<Vec<u32>>) -> schema::Fmi3Unknown {
    schema::Fmi3Unknown { value_reference: vr, dependencies: deps.map(AttrList), ..Default::default() }
}

/// Appends the declaration to fmi-export's metadata: what `Model::build_metadata` of
/// [`Fmi3Model`] does, so fmi-export's own `build_toplevel_metadata` describes our models.
pub(crate) fn append<M: Model>(variables: &mut schema::ModelVariables, structure: &mut schema::ModelStructure, vr_offset: u32) -> u32 {
    let vars = M::variables();
    let shift = |vrs: &[u32]| vrs.iter().map(|&d| d + vr_offset).collect::<Vec<_>>();
    for (vr, v) in vars.iter().enumerate() {
        variables.variables.push(scalar(vr as u32 + vr_offset, v));
    }
    for (vr, v) in vars.iter().enumerate() {
        if v.causality == Causality::Output {
            structure.unknowns.push(schema::VariableDependency::Output(unknown(vr as u32 + vr_offset, v.dependencies.map(shift))));
        }
    }
    let knowns: Vec<u32> =
        vars.iter().enumerate().filter(|(_, v)| v.is_initial_known()).map(|(vr, _)| vr as u32 + vr_offset).collect();
    for (vr, v) in vars.iter().enumerate() {
        if v.is_initial_unknown() {
            let deps = v.initial_dependencies.map(shift).unwrap_or_else(|| knowns.clone());
            structure.unknowns.push(schema::VariableDependency::InitialUnknown(unknown(vr as u32 + vr_offset, Some(deps))));
        }
    }
    vars.len() as u32
}

fn render<M: Model>(token: &str) -> String {
    let meta = <Fmi3Model<M> as ExportModel>::build_toplevel_metadata();
    let mut units: Vec<&str> = M::variables().iter().filter_map(|v| v.unit).collect();
    units.sort_unstable();
    units.dedup();
    let (start, stop, step) = M::DEFAULT_EXPERIMENT;
    let md = schema::Fmi3ModelDescription {
        fmi_version: "3.0".into(),
        model_name: M::MODEL_NAME.into(),
        instantiation_token: token.into(),
        description: Some(M::DESCRIPTION.into()),
        version: Some(M::VERSION.into()),
        generation_tool: Some(format!("uuv-fmi {} (fmi-export 0.3)", env!("CARGO_PKG_VERSION"))),
        variable_naming_convention: Some("flat".into()),
        co_simulation: Some(schema::Fmi3CoSimulation {
            model_identifier: M::MODEL_NAME.into(),
            can_get_and_set_fmu_state: Some(true),
            can_serialize_fmu_state: Some(true),
            can_handle_variable_communication_step_size: Some(true),
            provides_directional_derivatives: Some(false),
            provides_adjoint_derivatives: Some(false),
            max_output_derivative_order: Some(0),
            provides_intermediate_update: Some(false),
            might_return_early_from_do_step: Some(false),
            has_event_mode: Some(false),
            ..Default::default()
        }),
        unit_definitions: (!units.is_empty()).then(|| schema::UnitDefinitions {
            units: units.iter().map(|u| schema::Fmi3Unit { name: (*u).into(), ..Default::default() }).collect(),
        }),
        type_definitions: (!units.is_empty()).then(|| schema::TypeDefinitions {
            type_definitions: units
                .iter()
                .map(|u| {
                    schema::TypeDefinition::Float64(schema::Float64Type {
                        name: format!("Real.{u}"),
                        unit: Some((*u).into()),
                        ..Default::default()
                    })
                })
                .collect(),
        }),
        log_categories: Some(schema::LogCategories {
            categories: LOG_CATEGORIES
                .iter()
                .map(|(name, what)| schema::Category { name: (*name).into(), description: Some((*what).into()), ..Default::default() })
                .collect(),
        }),
        default_experiment: Some(schema::DefaultExperiment {
            start_time: Some(start),
            stop_time: Some(stop),
            step_size: Some(step),
            ..Default::default()
        }),
        model_variables: meta.model_variables,
        model_structure: meta.model_structure,
        ..Default::default()
    };
    // fmi-schema serialises what it built itself; a failure would be a bug in it, not input.
    fmi::schema::serialize(&md, false).expect("fmi-schema serialises its own model description") + "\n"
}

/// The instantiation token: a 128-bit FNV-1a hash of the description written with an empty
/// token, as the FMI 2.0 GUID is (a different variable list gives a different token).
pub fn instantiation_token<M: Model>() -> String {
    let h = fnv128(render::<M>("").as_bytes());
    format!("{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}", h >> 96, (h >> 80) & 0xffff, (h >> 64) & 0xffff, (h >> 48) & 0xffff, h & 0xffff_ffff_ffff)
}

/// modelDescription.xml of the FMI 3.0 flavour.
pub fn model_description<M: Model>() -> String {
    render::<M>(&instantiation_token::<M>())
}
