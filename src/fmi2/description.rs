//! The FMI 2.0 modelDescription.xml, generated from a model's declaration with serde and
//! quick-xml, and the GUID, which is a hash of that same content.

use serde::Serialize;

use super::instance::LOG_CATEGORIES;
use super::model::Model;
use super::variable::{Causality, Initial, VarType, Variability, Variable};

/// FNV-1a, 64 bit: checksums of serialised states and model tags.
pub fn fnv64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// FNV-1a, 128 bit: the GUID. Not cryptographic; it only has to change with the content.
pub fn fnv128(bytes: &[u8]) -> u128 {
    let mut h: u128 = 0x6c62_272e_07bb_0142_62b8_2175_6295_c58d;
    for &b in bytes {
        h ^= b as u128;
        h = h.wrapping_mul(0x0000_0000_0100_0000_0000_0000_0000_013b);
    }
    h
}

/// The GUID of a model: a hash of its model description (written with an empty GUID), so any
/// change of the interface, a default, a unit or a description gives a new GUID.
pub fn guid<M: Model>() -> String {
    let h = fnv128(render::<M>("").as_bytes());
    let s = format!("{h:032x}");
    format!("{{{}-{}-{}-{}-{}}}", &s[0..8], &s[8..12], &s[12..16], &s[16..20], &s[20..32])
}

/// The modelDescription.xml of a model.
pub fn model_description<M: Model>() -> String {
    render::<M>(&guid::<M>())
}

/// The SI base-unit exponents (kg, m, s, rad) of the units the models use.
fn base_unit(unit: &str) -> BaseUnit {
    let (kg, m, s, rad) = match unit {
        "m" => (0, 1, 0, 0),
        "s" => (0, 0, 1, 0),
        "rad" => (0, 0, 0, 1),
        "m/s" => (0, 1, -1, 0),
        "m/s2" => (0, 1, -2, 0),
        "rad/s" => (0, 0, -1, 1),
        "rad/s2" => (0, 0, -2, 1),
        "kg" => (1, 0, 0, 0),
        "kg.m2" => (1, 2, 0, 0),
        "kg/s" => (1, 0, -1, 0),
        "kg/m" => (1, -1, 0, 0),
        "kg.m2/s" => (1, 2, -1, 0),
        "N" => (1, 1, -2, 0),
        "N.m" => (1, 2, -2, 0),
        "1" => (0, 0, 0, 0),
        "1/m" => (0, -1, 0, 0),
        "kg/m2" => (1, -2, 0, 0),
        "1/s" => (0, 0, -1, 0),
        "1/s2" => (0, 0, -2, 0),
        "kg/s2" => (1, 0, -2, 0),
        "kg.m2/s2" => (1, 2, -2, 0),
        "m2/s5" => (0, 2, -5, 0),
        "m2.s" => (0, 2, 1, 0),
        other => panic!("unit '{other}' has no entry in fmi2::description::base_unit"),
    };
    let nz = |e: i32| (e != 0).then_some(e);
    BaseUnit { kg: nz(kg), m: nz(m), s: nz(s), rad: nz(rad) }
}

/// A number as the model description writes it: the shortest text that reads back exactly.
pub fn number(x: f64) -> String {
    format!("{x:?}")
}

fn causality(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::CalculatedParameter => "calculatedParameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Local => "local",
    }
}

fn variability(v: Variability) -> &'static str {
    match v {
        Variability::Constant => "constant",
        Variability::Fixed => "fixed",
        Variability::Tunable => "tunable",
        Variability::Discrete => "discrete",
        Variability::Continuous => "continuous",
    }
}

fn initial(i: Initial) -> &'static str {
    match i {
        Initial::Exact => "exact",
        Initial::Approx => "approx",
        Initial::Calculated => "calculated",
    }
}

fn index_list(vrs: impl IntoIterator<Item = u32>) -> String {
    vrs.into_iter().map(|vr| (vr + 1).to_string()).collect::<Vec<_>>().join(" ")
}

fn render<M: Model>(guid: &str) -> String {
    let vars = M::variables();
    let (start, stop, step) = M::DEFAULT_EXPERIMENT;
    let mut units: Vec<&'static str> = Vec::new();
    for u in vars.iter().filter_map(|v| v.unit) {
        if !units.contains(&u) {
            units.push(u);
        }
    }
    let knowns: Vec<u32> = (0..vars.len() as u32).filter(|&i| vars[i as usize].is_initial_known()).collect();
    let outputs: Vec<Unknown> = (0..vars.len() as u32)
        .filter(|&i| vars[i as usize].causality == Causality::Output)
        .map(|i| Unknown { index: i + 1, dependencies: vars[i as usize].dependencies.map(|d| index_list(d.iter().copied())) })
        .collect();
    let initial_unknowns: Vec<Unknown> = (0..vars.len() as u32)
        .filter(|&i| vars[i as usize].is_initial_unknown())
        .map(|i| {
            let deps = vars[i as usize].initial_dependencies.map(|d| d.to_vec()).unwrap_or_else(|| knowns.clone());
            Unknown { index: i + 1, dependencies: Some(index_list(deps)) }
        })
        .collect();

    let md = ModelDescription {
        fmi_version: "2.0",
        model_name: M::MODEL_NAME,
        guid,
        description: M::DESCRIPTION,
        version: M::VERSION,
        generation_tool: concat!("uuv-fmi ", env!("CARGO_PKG_VERSION")),
        variable_naming_convention: "flat",
        number_of_event_indicators: 0,
        co_simulation: CoSimulation {
            model_identifier: M::MODEL_NAME,
            needs_execution_tool: false,
            can_handle_variable_communication_step_size: true,
            can_interpolate_inputs: false,
            max_output_derivative_order: 0,
            can_run_asynchronuously: false,
            can_be_instantiated_only_once_per_process: false,
            can_not_use_memory_management_functions: true,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            provides_directional_derivative: false,
        },
        unit_definitions: (!units.is_empty()).then(|| UnitDefinitions {
            units: units.iter().map(|&name| Unit { name, base_unit: base_unit(name) }).collect(),
        }),
        log_categories: LogCategories {
            categories: LOG_CATEGORIES.iter().map(|&(name, description)| Category { name, description }).collect(),
        },
        default_experiment: DefaultExperiment { start_time: number(start), stop_time: number(stop), step_size: number(step) },
        model_variables: ModelVariables { variables: vars.iter().enumerate().map(|(i, v)| scalar_variable(i as u32, v)).collect() },
        model_structure: ModelStructure {
            outputs: (!outputs.is_empty()).then_some(Unknowns { unknowns: outputs }),
            initial_unknowns: (!initial_unknowns.is_empty()).then_some(Unknowns { unknowns: initial_unknowns }),
        },
    };
    let mut xml = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let mut ser = quick_xml::se::Serializer::new(&mut xml);
    ser.indent(' ', 2);
    md.serialize(ser).expect("the model description serialises");
    xml.push('\n');
    xml
}

fn scalar_variable(vr: u32, v: &Variable) -> ScalarVariable {
    let start = v.has_start().then(|| match v.ty {
        VarType::Real => number(v.start),
        VarType::Integer => (v.start as i32).to_string(),
        VarType::Boolean => (if v.start != 0.0 { "true" } else { "false" }).to_string(),
    });
    let attrs = TypeAttrs {
        start,
        unit: v.unit,
        min: v.min.map(|x| if v.ty == VarType::Integer { (x as i32).to_string() } else { number(x) }),
        max: v.max.map(|x| if v.ty == VarType::Integer { (x as i32).to_string() } else { number(x) }),
    };
    let (real, integer, boolean) = match v.ty {
        VarType::Real => (Some(attrs), None, None),
        VarType::Integer => (None, Some(TypeAttrs { unit: None, ..attrs }), None),
        VarType::Boolean => (None, None, Some(TypeAttrs { unit: None, min: None, max: None, ..attrs })),
    };
    ScalarVariable {
        name: v.name,
        value_reference: vr,
        description: (!v.description.is_empty()).then_some(v.description),
        causality: causality(v.causality),
        variability: variability(v.variability),
        initial: if v.causality == Causality::Input { None } else { v.initial.map(initial) },
        real,
        integer,
        boolean,
    }
}

#[derive(Serialize)]
#[serde(rename = "fmiModelDescription")]
struct ModelDescription<'a> {
    #[serde(rename = "@fmiVersion")]
    fmi_version: &'static str,
    #[serde(rename = "@modelName")]
    model_name: &'static str,
    #[serde(rename = "@guid")]
    guid: &'a str,
    #[serde(rename = "@description")]
    description: &'static str,
    #[serde(rename = "@version")]
    version: &'static str,
    #[serde(rename = "@generationTool")]
    generation_tool: &'static str,
    #[serde(rename = "@variableNamingConvention")]
    variable_naming_convention: &'static str,
    #[serde(rename = "@numberOfEventIndicators")]
    number_of_event_indicators: u32,
    #[serde(rename = "CoSimulation")]
    co_simulation: CoSimulation,
    #[serde(rename = "UnitDefinitions", skip_serializing_if = "Option::is_none")]
    unit_definitions: Option<UnitDefinitions>,
    #[serde(rename = "LogCategories")]
    log_categories: LogCategories,
    #[serde(rename = "DefaultExperiment")]
    default_experiment: DefaultExperiment,
    #[serde(rename = "ModelVariables")]
    model_variables: ModelVariables,
    #[serde(rename = "ModelStructure")]
    model_structure: ModelStructure,
}

#[derive(Serialize)]
struct CoSimulation {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: &'static str,
    #[serde(rename = "@needsExecutionTool")]
    needs_execution_tool: bool,
    #[serde(rename = "@canHandleVariableCommunicationStepSize")]
    can_handle_variable_communication_step_size: bool,
    #[serde(rename = "@canInterpolateInputs")]
    can_interpolate_inputs: bool,
    #[serde(rename = "@maxOutputDerivativeOrder")]
    max_output_derivative_order: u32,
    #[serde(rename = "@canRunAsynchronuously")]
    can_run_asynchronuously: bool,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess")]
    can_be_instantiated_only_once_per_process: bool,
    #[serde(rename = "@canNotUseMemoryManagementFunctions")]
    can_not_use_memory_management_functions: bool,
    #[serde(rename = "@canGetAndSetFMUstate")]
    can_get_and_set_fmu_state: bool,
    #[serde(rename = "@canSerializeFMUstate")]
    can_serialize_fmu_state: bool,
    #[serde(rename = "@providesDirectionalDerivative")]
    provides_directional_derivative: bool,
}

#[derive(Serialize)]
struct UnitDefinitions {
    #[serde(rename = "Unit")]
    units: Vec<Unit>,
}

#[derive(Serialize)]
struct Unit {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "BaseUnit")]
    base_unit: BaseUnit,
}

#[derive(Serialize)]
struct BaseUnit {
    #[serde(rename = "@kg", skip_serializing_if = "Option::is_none")]
    kg: Option<i32>,
    #[serde(rename = "@m", skip_serializing_if = "Option::is_none")]
    m: Option<i32>,
    #[serde(rename = "@s", skip_serializing_if = "Option::is_none")]
    s: Option<i32>,
    #[serde(rename = "@rad", skip_serializing_if = "Option::is_none")]
    rad: Option<i32>,
}

#[derive(Serialize)]
struct LogCategories {
    #[serde(rename = "Category")]
    categories: Vec<Category>,
}

#[derive(Serialize)]
struct Category {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@description")]
    description: &'static str,
}

#[derive(Serialize)]
struct DefaultExperiment {
    #[serde(rename = "@startTime")]
    start_time: String,
    #[serde(rename = "@stopTime")]
    stop_time: String,
    #[serde(rename = "@stepSize")]
    step_size: String,
}

#[derive(Serialize)]
struct ModelVariables {
    #[serde(rename = "ScalarVariable")]
    variables: Vec<ScalarVariable>,
}

#[derive(Serialize)]
struct ScalarVariable {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@valueReference")]
    value_reference: u32,
    #[serde(rename = "@description", skip_serializing_if = "Option::is_none")]
    description: Option<&'static str>,
    #[serde(rename = "@causality")]
    causality: &'static str,
    #[serde(rename = "@variability")]
    variability: &'static str,
    #[serde(rename = "@initial", skip_serializing_if = "Option::is_none")]
    initial: Option<&'static str>,
    #[serde(rename = "Real", skip_serializing_if = "Option::is_none")]
    real: Option<TypeAttrs>,
    #[serde(rename = "Integer", skip_serializing_if = "Option::is_none")]
    integer: Option<TypeAttrs>,
    #[serde(rename = "Boolean", skip_serializing_if = "Option::is_none")]
    boolean: Option<TypeAttrs>,
}

#[derive(Serialize)]
struct TypeAttrs {
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    start: Option<String>,
    #[serde(rename = "@unit", skip_serializing_if = "Option::is_none")]
    unit: Option<&'static str>,
    #[serde(rename = "@min", skip_serializing_if = "Option::is_none")]
    min: Option<String>,
    #[serde(rename = "@max", skip_serializing_if = "Option::is_none")]
    max: Option<String>,
}

#[derive(Serialize)]
struct ModelStructure {
    #[serde(rename = "Outputs", skip_serializing_if = "Option::is_none")]
    outputs: Option<Unknowns>,
    #[serde(rename = "InitialUnknowns", skip_serializing_if = "Option::is_none")]
    initial_unknowns: Option<Unknowns>,
}

#[derive(Serialize)]
struct Unknowns {
    #[serde(rename = "Unknown")]
    unknowns: Vec<Unknown>,
}

#[derive(Serialize)]
struct Unknown {
    #[serde(rename = "@index")]
    index: u32,
    #[serde(rename = "@dependencies", skip_serializing_if = "Option::is_none")]
    dependencies: Option<String>,
}

/// documentation/index.html: the model's own text and a table of every variable.
pub fn documentation_html<M: Model>() -> String {
    fn esc(s: &str) -> String {
        s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
    }
    let mut rows = String::new();
    for (vr, v) in M::variables().iter().enumerate() {
        let start = if v.has_start() { number(v.start) } else { String::new() };
        let range = match (v.min, v.max) {
            (None, None) => String::new(),
            (min, max) => format!(
                "[{}, {}]",
                min.map(number).unwrap_or_else(|| "-inf".into()),
                max.map(number).unwrap_or_else(|| "inf".into())
            ),
        };
        rows.push_str(&format!(
            "<tr><td><code>{}</code></td><td>{vr}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            esc(v.name),
            v.ty.name(),
            causality(v.causality),
            variability(v.variability),
            esc(v.unit.unwrap_or("")),
            start,
            range,
            esc(v.description)
        ));
    }
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head><meta charset=\"utf-8\"><title>{name}</title>\n\
<style>body{{font-family:sans-serif;max-width:70em;margin:2em auto}}table{{border-collapse:collapse}}td,th{{border:1px solid #aaa;padding:.2em .5em;vertical-align:top}}</style>\n\
</head>\n<body>\n<h1>{name}</h1>\n<p>{desc}</p>\n<p>FMI 2.0 Co-Simulation, version {version}, GUID <code>{guid}</code>. \
Default experiment: start {start} s, stop {stop} s, step {step} s.</p>\n{text}\n<h2>Variables</h2>\n\
<table>\n<tr><th>name</th><th>value reference</th><th>type</th><th>causality</th><th>variability</th><th>unit</th><th>start</th><th>range</th><th>description</th></tr>\n{rows}</table>\n\
<h2>Capabilities</h2>\n<p>Variable communication step size; FMU state get/set and serialisation; no directional derivatives, \
no input interpolation. Log categories: {cats}.</p>\n</body>\n</html>\n",
        name = esc(M::MODEL_NAME),
        desc = esc(M::DESCRIPTION),
        version = esc(M::VERSION),
        guid = guid::<M>(),
        start = number(M::DEFAULT_EXPERIMENT.0),
        stop = number(M::DEFAULT_EXPERIMENT.1),
        step = number(M::DEFAULT_EXPERIMENT.2),
        text = M::DOCUMENTATION_HTML,
        cats = LOG_CATEGORIES.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", "),
    )
}
