//! JSON Schema (draft 2020-12) of a message, derived from the serde form of
//! its default value: every message is fixed-size (numbers, fixed arrays,
//! nested structs), so the default value has the full shape. Stock MCAP
//! tools and Foxglove read the channels with it, without our code.

use crate::message::Message;
use serde_json::{json, Map, Value};

fn schema_of(v: &Value) -> Value {
    match v {
        Value::Object(m) => {
            let props: Map<String, Value> = m.iter().map(|(k, v)| (k.clone(), schema_of(v))).collect();
            let required: Vec<&String> = m.keys().collect();
            json!({ "type": "object", "properties": props, "required": required, "additionalProperties": false })
        }
        Value::Array(a) => {
            let items = a.first().map(schema_of).unwrap_or_else(|| json!({}));
            json!({ "type": "array", "items": items, "minItems": a.len(), "maxItems": a.len() })
        }
        // Integers (u32/u64 fields) serialize without a fraction, floats with.
        Value::Number(n) if n.is_f64() => json!({ "type": "number" }),
        Value::Number(_) => json!({ "type": "integer", "minimum": 0 }),
        Value::Bool(_) => json!({ "type": "boolean" }),
        Value::String(_) => json!({ "type": "string" }),
        // Non-finite floats serialize as null in JSON.
        Value::Null => json!({ "type": ["number", "null"] }),
    }
}

/// The JSON Schema of `T`'s JSON messages.
pub fn json_schema<T: Message>() -> Value {
    let v = serde_json::to_value(T::default()).unwrap_or(Value::Null);
    let mut s = schema_of(&v);
    if let Value::Object(m) = &mut s {
        m.insert("$schema".into(), json!("https://json-schema.org/draft/2020-12/schema"));
        m.insert("title".into(), json!(T::TYPE_NAME));
    }
    // f64 fields may carry NaN/Inf (a fault being recorded): JSON writes null.
    allow_null_numbers(&mut s);
    s
}

fn allow_null_numbers(s: &mut Value) {
    if let Value::Object(m) = s {
        if m.get("type") == Some(&json!("number")) {
            m.insert("type".into(), json!(["number", "null"]));
        }
        for (_, v) in m.iter_mut() {
            allow_null_numbers(v);
        }
    }
}

/// Whether `v` has the shape `schema` describes (the subset of JSON
/// Schema [`json_schema`] emits): used by the tests and by `ground report`
/// to refuse a recording of another schema.
pub fn conforms(schema: &Value, v: &Value) -> bool {
    let ty = schema.get("type");
    let is = |t: &str| match ty {
        Some(Value::String(s)) => s == t,
        Some(Value::Array(a)) => a.iter().any(|x| x == t),
        _ => false,
    };
    match v {
        Value::Object(m) if is("object") => {
            let Some(Value::Object(props)) = schema.get("properties") else { return false };
            props.len() == m.len() && m.iter().all(|(k, v)| props.get(k).is_some_and(|p| conforms(p, v)))
        }
        Value::Array(a) if is("array") => {
            let n = schema.get("minItems").and_then(Value::as_u64).unwrap_or(0) as usize;
            a.len() == n && schema.get("items").is_some_and(|it| a.iter().all(|x| conforms(it, x)))
        }
        Value::Number(n) if is("integer") => n.is_u64(),
        Value::Number(_) => is("number"),
        Value::Null => is("null"),
        Value::Bool(_) => is("boolean"),
        Value::String(_) => is("string"),
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use msgs::messages::{ActuatorCommand, Event, SensorFrame, Telemetry};

    fn check<T: Message>(t: T) {
        let s = json_schema::<T>();
        assert_eq!(s["title"], T::TYPE_NAME);
        assert!(conforms(&s, &serde_json::to_value(t).unwrap()), "{}", T::TYPE_NAME);
        // A message with a field missing does not conform.
        let mut v = serde_json::to_value(t).unwrap();
        v.as_object_mut().unwrap().remove("header");
        assert!(!conforms(&s, &v));
    }

    #[test]
    fn every_message_conforms_to_its_schema() {
        let mut f = SensorFrame::default();
        f.measurement.applied[3] = 1.5;
        f.measurement.switches[2] = 7;
        check(f);
        let mut c = ActuatorCommand::default();
        c.command[0] = f64::NAN; // recorded as null
        check(c);
        check(Telemetry::default());
        check(Event::new(Default::default(), msgs::messages::EventKind::SafeEntered, "stale_sensors"));
    }
}
