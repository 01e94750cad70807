//! The four recorded topics and the trait their messages share.

use msgs::messages::{topic, ActuatorCommand, Event, Header, SensorFrame, Telemetry};
use msgs::Dims;
use serde::de::DeserializeOwned;
use serde::Serialize;

/// A recorded topic.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Topic {
    Sensor,
    Command,
    Telemetry,
    Events,
}

impl Topic {
    pub const ALL: [Topic; 4] = [Topic::Sensor, Topic::Command, Topic::Telemetry, Topic::Events];

    /// The topic's name on the bus (`sffr/<instance>/<name>`).
    pub fn name(self) -> &'static str {
        match self {
            Topic::Sensor => topic::SENSOR,
            Topic::Command => topic::COMMAND,
            Topic::Telemetry => topic::TELEMETRY,
            Topic::Events => topic::EVENTS,
        }
    }

    pub fn index(self) -> usize {
        self as usize
    }
}

/// A message with our header, its topic and its schema's type name.
pub trait Message: Serialize + DeserializeOwned + Default + Copy {
    const TOPIC: Topic;
    /// The versioned type name (the iceoryx2 type name).
    const TYPE_NAME: &'static str;
    fn header(&self) -> &Header;
    /// Every array at its capacity (the JSON Schema's sample).
    fn full() -> Self;
    /// Every array of its header's robot's length (an event has none).
    fn has_shape(&self) -> bool;
    /// The message as one of the four kinds (for code that treats them apart).
    fn as_ref(&self) -> MessageRef<'_>;
}

/// A borrowed message of one of the four topics.
#[derive(Clone, Copy, Debug)]
pub enum MessageRef<'a> {
    Sensor(&'a SensorFrame),
    Command(&'a ActuatorCommand),
    Telemetry(&'a Telemetry),
    Event(&'a Event),
}

/// A simulated time as the ns of a log or message timestamp; a negative or
/// non-finite time (a fault being recorded) is 0.
pub fn sim_time_ns(t_s: f64) -> u64 {
    if t_s.is_finite() && t_s > 0.0 {
        (t_s * 1e9).round() as u64
    } else {
        0
    }
}

macro_rules! message {
    ($t:ty, $topic:expr, $name:literal, $variant:ident, $full:expr, $shape:expr) => {
        impl Message for $t {
            const TOPIC: Topic = $topic;
            const TYPE_NAME: &'static str = $name;
            fn header(&self) -> &Header {
                &self.header
            }
            fn full() -> Self {
                $full
            }
            fn has_shape(&self) -> bool {
                $shape(self)
            }
            fn as_ref(&self) -> MessageRef<'_> {
                MessageRef::$variant(self)
            }
        }
    };
}

message!(
    SensorFrame,
    Topic::Sensor,
    "sffr.SensorFrame.v4",
    Sensor,
    SensorFrame::zeroed(Dims::CAPACITY),
    SensorFrame::has_shape
);
message!(
    ActuatorCommand,
    Topic::Command,
    "sffr.ActuatorCommand.v4",
    Command,
    ActuatorCommand::zeroed(Dims::CAPACITY),
    ActuatorCommand::has_shape
);
message!(
    Telemetry,
    Topic::Telemetry,
    "sffr.Telemetry.v8",
    Telemetry,
    {
        let mut t = Telemetry::zeroed(Dims::CAPACITY);
        t.loop_stats.phases = msgs::Bounded::full();
        t
    },
    Telemetry::has_shape
);
message!(Event, Topic::Events, "sffr.Event.v4", Event, Event::default(), |_: &Event| true);

#[cfg(test)]
mod tests {
    use super::*;
    use iceoryx2::prelude::ZeroCopySend;

    /// The recorded type names are the iceoryx2 type names.
    #[test]
    fn type_names_match_the_bus() {
        fn bus_name<T: ZeroCopySend>() -> &'static str {
            unsafe { <T as ZeroCopySend>::type_name() }
        }
        assert_eq!(SensorFrame::TYPE_NAME, bus_name::<SensorFrame>());
        assert_eq!(ActuatorCommand::TYPE_NAME, bus_name::<ActuatorCommand>());
        assert_eq!(Telemetry::TYPE_NAME, bus_name::<Telemetry>());
        assert_eq!(Event::TYPE_NAME, bus_name::<Event>());
    }
}
