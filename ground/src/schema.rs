//! JSON Schema (draft 2020-12) of a message, derived from the serde form of
//! two values: its default (every per-robot array empty) and its
//! [`Message::full`] (every one at its capacity). An array of the same
//! length in both is fixed; one that differs is a robot's, of 0 to its
//! capacity entries. Stock MCAP tools and Foxglove read the channels with
//! it, without our code.

use crate::message::Message;
use serde_json::{json, Map, Value};

/// `empty`: the value with its robot arrays empty; `full`: at capacity.
fn schema_of(empty: &Value, full: &Value) -> Value {
    match (empty, full) {
        (Value::Object(e), Value::Object(f)) => {
            let props: Map<String, Value> =
                f.iter().map(|(k, v)| (k.clone(), schema_of(e.get(k).unwrap_or(&Value::Null), v))).collect();
            let required: Vec<&String> = f.keys().collect();
            json!({ "type": "object", "properties": props, "required": required, "additionalProperties": false })
        }
        (e, Value::Array(a)) => {
            let min = e.as_array().map_or(0, Vec::len);
            let items = match (e.as_array().and_then(|e| e.first()), a.first()) {
                (Some(x), Some(y)) => schema_of(x, y),
                (None, Some(y)) => schema_of(y, y),
                _ => json!({}),
            };
            json!({ "type": "array", "items": items, "minItems": min, "maxItems": a.len() })
        }
        (_, v) => scalar_schema(v),
    }
}

fn scalar_schema(v: &Value) -> Value {
    match v {
        Value::Object(_) | Value::Array(_) => schema_of(v, v),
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
    let empty = serde_json::to_value(T::default()).unwrap_or(Value::Null);
    let full = serde_json::to_value(T::full()).unwrap_or(Value::Null);
    let mut s = schema_of(&empty, &full);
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
            let items = |k| schema.get(k).and_then(Value::as_u64).unwrap_or(0) as usize;
            (items("minItems")..=items("maxItems")).contains(&a.len())
                && schema.get("items").is_some_and(|it| a.iter().all(|x| conforms(it, x)))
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
        // Nor does one with an array past its capacity.
        let mut v = serde_json::to_value(T::full()).unwrap();
        if let Some(a) = find_bounded(&mut v) {
            a.push(json!(0.0));
            assert!(!conforms(&s, &v), "{}: an array past its capacity conforms", T::TYPE_NAME);
        }
    }

    /// The first array of more than six numbers (a per-DOF one) in `v`.
    fn find_bounded(v: &mut Value) -> Option<&mut Vec<Value>> {
        match v {
            Value::Array(a) if a.len() > 6 => Some(a),
            Value::Object(m) => m.values_mut().find_map(find_bounded),
            _ => None,
        }
    }

    #[test]
    fn every_message_conforms_to_its_schema() {
        let dims = msgs::Dims::new(8, 2).unwrap();
        let mut f = SensorFrame::zeroed(dims);
        f.measurement.applied[3] = 1.5;
        f.measurement.switches[2] = 7;
        check(f);
        check(SensorFrame::zeroed(msgs::Dims::new(1, 1).unwrap()));
        let mut c = ActuatorCommand::zeroed(dims);
        c.command[0] = f64::NAN; // recorded as null
        check(c);
        check(Telemetry::zeroed(dims));
        check(Telemetry::full());
        check(Event::new(Default::default(), msgs::messages::EventKind::SafeEntered, "stale_sensors"));
    }
}
