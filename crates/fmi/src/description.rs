//! modelDescription.xml for FMI 2.0 co-simulation, written with quick-xml.

use crate::variables::{Kind, Layout};
use quick_xml::Writer;
use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, Event};

/// The FMU's model identifier: the shared library is `binaries/<platform>/cotopp.so`.
pub const MODEL_IDENTIFIER: &str = "cotopp";

/// SI units of the variables, as FMI 2.0 unit definitions.
const UNITS: [(&str, &[(&str, &str)]); 9] = [
    ("m", &[("m", "1")]),
    ("rad", &[("rad", "1")]),
    ("rad/s", &[("s", "-1"), ("rad", "1")]),
    ("rad/s2", &[("s", "-2"), ("rad", "1")]),
    ("N.m", &[("kg", "1"), ("m", "2"), ("s", "-2")]),
    ("N", &[("kg", "1"), ("m", "1"), ("s", "-2")]),
    ("s", &[("s", "1")]),
    ("1/s", &[("s", "-1")]),
    ("1/s2", &[("s", "-2")]),
];

/// `stop_time`: the DefaultExperiment's stop time (T with the default parameters and options, rounded up).
pub fn model_description(layout: &Layout, stop_time: Option<f64>) -> String {
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    let mut put = |e: Event| w.write_event(e).expect("writing to memory cannot fail");
    put(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)));
    let mut root = BytesStart::new("fmiModelDescription");
    root.push_attribute(("fmiVersion", "2.0"));
    root.push_attribute(("modelName", layout.model_name.as_str()));
    root.push_attribute(("guid", layout.guid.as_str()));
    root.push_attribute((
        "description",
        "Time-optimal motion of cooperating robot arms carrying one object (cotopp planner)",
    ));
    root.push_attribute(("generationTool", concat!("cotopp ", env!("CARGO_PKG_VERSION"))));
    root.push_attribute(("variableNamingConvention", "structured"));
    root.push_attribute(("numberOfEventIndicators", "0"));
    put(Event::Start(root));

    let mut cs = BytesStart::new("CoSimulation");
    for (k, v) in [
        ("modelIdentifier", MODEL_IDENTIFIER),
        ("needsExecutionTool", "false"),
        ("canHandleVariableCommunicationStepSize", "true"),
        ("canInterpolateInputs", "false"),
        ("maxOutputDerivativeOrder", "0"),
        ("canRunAsynchronuously", "false"),
        ("canBeInstantiatedOnlyOncePerProcess", "false"),
        ("canNotUseMemoryManagementFunctions", "true"),
        ("canGetAndSetFMUstate", "true"),
        ("canSerializeFMUstate", "true"),
        ("providesDirectionalDerivative", "false"),
    ] {
        cs.push_attribute((k, v));
    }
    put(Event::Empty(cs));

    put(Event::Start(BytesStart::new("UnitDefinitions")));
    for (name, base) in UNITS {
        let mut u = BytesStart::new("Unit");
        u.push_attribute(("name", name));
        put(Event::Start(u));
        let mut b = BytesStart::new("BaseUnit");
        for (k, v) in base {
            b.push_attribute((*k, *v));
        }
        put(Event::Empty(b));
        put(Event::End(BytesEnd::new("Unit")));
    }
    put(Event::End(BytesEnd::new("UnitDefinitions")));

    let mut ex = BytesStart::new("DefaultExperiment");
    ex.push_attribute(("startTime", "0"));
    let stop = stop_time.map(|t| format!("{}", (t * 100.0).ceil() / 100.0 + 0.05));
    if let Some(stop) = &stop {
        ex.push_attribute(("stopTime", stop.as_str()));
    }
    put(Event::Empty(ex));

    let vars = layout.variables();
    put(Event::Start(BytesStart::new("ModelVariables")));
    for v in &vars {
        let mut sv = BytesStart::new("ScalarVariable");
        let vr = v.vr.to_string();
        sv.push_attribute(("name", v.name.as_str()));
        sv.push_attribute(("valueReference", vr.as_str()));
        sv.push_attribute(("description", v.description.as_str()));
        sv.push_attribute(("causality", v.causality));
        sv.push_attribute(("variability", v.variability));
        if let Some(i) = v.initial {
            sv.push_attribute(("initial", i));
        }
        put(Event::Start(sv));
        let tag = match v.kind {
            Kind::Real => "Real",
            Kind::Integer => "Integer",
            Kind::Boolean => "Boolean",
            Kind::String => "String",
        };
        let mut t = BytesStart::new(tag);
        if let Some(u) = v.unit {
            t.push_attribute(("unit", u));
        }
        if let Some(s) = &v.start {
            t.push_attribute(("start", s.as_str()));
        }
        put(Event::Empty(t));
        put(Event::End(BytesEnd::new("ScalarVariable")));
    }
    put(Event::End(BytesEnd::new("ModelVariables")));

    // Outputs depend on no inputs (there are none); initially, every output and the
    // calculated parameter depend on the parameters.
    let index = |name: &str| vars.iter().position(|v| v.name == name).unwrap() + 1;
    let params: Vec<String> = [
        "torqueScale",
        "startTime",
        "velocityScale",
        "accelerationScale",
        "gridPoints",
        "task",
        "solver",
        "loadSharing",
    ]
    .iter()
    .map(|n| index(n))
    .collect::<std::collections::BTreeSet<_>>()
    .iter()
    .map(|i| i.to_string())
    .collect();
    let deps = params.join(" ");
    put(Event::Start(BytesStart::new("ModelStructure")));
    put(Event::Start(BytesStart::new("Outputs")));
    for (i, v) in vars.iter().enumerate() {
        if v.causality == "output" {
            let mut u = BytesStart::new("Unknown");
            let idx = (i + 1).to_string();
            u.push_attribute(("index", idx.as_str()));
            u.push_attribute(("dependencies", ""));
            put(Event::Empty(u));
        }
    }
    put(Event::End(BytesEnd::new("Outputs")));
    put(Event::Start(BytesStart::new("InitialUnknowns")));
    for (i, v) in vars.iter().enumerate() {
        if v.causality == "output" || v.causality == "calculatedParameter" {
            let mut u = BytesStart::new("Unknown");
            let idx = (i + 1).to_string();
            u.push_attribute(("index", idx.as_str()));
            u.push_attribute(("dependencies", deps.as_str()));
            put(Event::Empty(u));
        }
    }
    put(Event::End(BytesEnd::new("InitialUnknowns")));
    put(Event::End(BytesEnd::new("ModelStructure")));
    put(Event::End(BytesEnd::new("fmiModelDescription")));
    String::from_utf8(w.into_inner()).expect("quick-xml writes UTF-8")
}
