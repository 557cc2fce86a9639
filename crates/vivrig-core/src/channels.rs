//! The one table of logged channels, declared once: each one's name, group, unit, axis and
//! description, in the order of a log record's values. From this declaration come the
//! record's indices (`idx`), the sensor sample the hardware fills (`Sensors`, one field per
//! sensor channel), the names faults and analog inputs use for a sensor (`SensorChannel`),
//! the truth a simulation reports (`Truth`), the writes of both into a record, and the table
//! Python reads (`vivrig._core.CHANNELS`: the recorder, the analysis, the CSV mapping, the
//! monitor's page and docs/run-format.md's table all take it from there), as LinuxCNC's
//! `.comp` files declare each pin once.

use crate::error::{Error, Result};

/// Where a channel lives in the run record.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Group {
    /// What the rig measures and commands: a hardware run has these.
    Channels,
    /// What only a simulation knows.
    Truth,
}

impl Group {
    pub fn name(self) -> &'static str {
        match self {
            Group::Channels => "channels",
            Group::Truth => "truth",
        }
    }
}

/// Who writes a channel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Source {
    /// The hardware's reading (a field of `Sensors`).
    Sensor,
    /// The loop: its clock, commands, sums, phase.
    Loop,
    /// A simulation's truth (a field of `Truth`).
    Truth,
}

impl Source {
    pub fn name(self) -> &'static str {
        match self {
            Source::Sensor => "sensor",
            Source::Loop => "loop",
            Source::Truth => "truth",
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ChannelInfo {
    pub name: &'static str,
    pub group: Group,
    pub source: Source,
    pub unit: &'static str,
    /// The axis a channel belongs to (0 cross-flow, 1 in-line); None for channels of every run.
    pub axis: Option<usize>,
    /// Whether the record deflates it: a clock, a code, or a signal that is often zero or
    /// constant (tens to hundreds of times smaller, at little cost). Positions and commands
    /// fill their mantissas (deflate gains 10–20 %), and the load cells' 16-bit readings gain
    /// 2.8× at a cost above the loop's own per sample: those are stored plain.
    pub compress: bool,
    pub description: &'static str,
}

macro_rules! channel_table {
    (
        clock { $t:ident $t_name:ident $t_unit:literal, $t_desc:literal; }
        sensors { $( $s:ident $s_field:ident $s_unit:literal $s_axis:expr, $s_z:literal, $s_desc:literal; )* }
        computed { $( $c:ident $c_name:ident $c_unit:literal $c_axis:expr, $c_z:literal, $c_desc:literal; )* }
        truth { $( $x:ident $x_field:ident $x_unit:literal $x_axis:expr, $x_z:literal, $x_desc:literal; )* }
    ) => {
        #[allow(non_camel_case_types, clippy::upper_case_acronyms)]
        #[repr(usize)]
        enum Column { $t, $($s,)* $($c,)* $($x,)* Count }

        /// Index of each channel in a log record.
        pub mod idx {
            pub const $t: usize = super::Column::$t as usize;
            $( pub const $s: usize = super::Column::$s as usize; )*
            $( pub const $c: usize = super::Column::$c as usize; )*
            $( pub const $x: usize = super::Column::$x as usize; )*
        }

        pub const N_CHANNELS: usize = Column::Count as usize;

        pub const CHANNELS: [ChannelInfo; N_CHANNELS] = [
            ChannelInfo { name: stringify!($t_name), group: Group::Channels, source: Source::Loop,
                          unit: $t_unit, axis: None, compress: true, description: $t_desc },
            $( ChannelInfo { name: stringify!($s_field), group: Group::Channels, source: Source::Sensor,
                             unit: $s_unit, axis: $s_axis, compress: $s_z, description: $s_desc }, )*
            $( ChannelInfo { name: stringify!($c_name), group: Group::Channels, source: Source::Loop,
                             unit: $c_unit, axis: $c_axis, compress: $c_z, description: $c_desc }, )*
            $( ChannelInfo { name: stringify!($x_field), group: Group::Truth, source: Source::Truth,
                             unit: $x_unit, axis: $x_axis, compress: $x_z, description: $x_desc }, )*
        ];

        /// One sample of everything the hardware reads, in SI units: one field per sensor
        /// channel of the table.
        #[derive(Clone, Copy, Debug, Default, PartialEq)]
        pub struct Sensors {
            /// Sequence number of the A/D conversion; unchanged means the input is stale.
            pub seq: u64,
            $( #[doc = $s_desc] pub $s_field: f64, )*
        }

        impl Sensors {
            /// Write every sensor channel into its column of a record.
            #[inline]
            pub fn log(&self, rec: &mut [f64; N_CHANNELS]) {
                $( rec[idx::$s] = self.$s_field; )*
            }
        }

        /// A sensor channel by its name in the table: what a fault acts on, what an analog
        /// input carries.
        #[allow(non_camel_case_types, clippy::upper_case_acronyms)]
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum SensorChannel { $($s),* }

        impl SensorChannel {
            pub const ALL: &'static [SensorChannel] = &[$(SensorChannel::$s),*];

            pub fn name(self) -> &'static str {
                match self { $( SensorChannel::$s => stringify!($s_field), )* }
            }

            /// The reading's place in a sample.
            #[inline]
            pub fn slot(self, s: &mut Sensors) -> &mut f64 {
                match self { $( SensorChannel::$s => &mut s.$s_field, )* }
            }

            /// The reading in a sample.
            #[inline]
            pub fn get(self, s: &Sensors) -> f64 {
                match self { $( SensorChannel::$s => s.$s_field, )* }
            }
        }

        /// What only a simulation knows: the true state and the true fluid forces.
        #[derive(Clone, Copy, Debug, Default, PartialEq)]
        pub struct Truth {
            $( #[doc = $x_desc] pub $x_field: f64, )*
        }

        impl Truth {
            /// Write every truth channel into its column of a record.
            #[inline]
            pub fn log(&self, rec: &mut [f64; N_CHANNELS]) {
                $( rec[idx::$x] = self.$x_field; )*
            }
        }
    };
}

channel_table! {
    clock {
        T t "s", "time since the start of the run";
    }
    sensors {
        Y y "m" None, false, "measured position (encoder)";
        X x "m" Some(1), false, "measured in-line position";
        LIFT_A lift_a "N" None, false, "load cell at end a, after amplifier and A/D";
        LIFT_B lift_b "N" None, false, "load cell at end b, after amplifier and A/D";
        DRAG drag "N" None, true, "in-line force";
        U u "m/s" None, true, "carriage speed";
    }
    computed {
        Y_CMD y_cmd "m" None, false, "commanded position, the integrated velocity command";
        V_CMD v_cmd "m/s" None, false, "velocity command after the supervisor";
        X_CMD x_cmd "m" Some(1), false,
            "commanded in-line position, the integrated in-line velocity command";
        VX_CMD vx_cmd "m/s" Some(1), false, "in-line velocity command after the supervisor";
        LIFT lift "N" None, false,
            "total measured lift, lift_a + lift_b (fluid force plus inertia)";
        F_EXT f_ext "N" None, true, "software force, unfiltered";
        F_EXT_FILTERED f_ext_filtered "N" None, true,
            "software force after the amplifier's filter model";
        STATE state "1" None, true,
            "run phase code (docs/runtime.md): 2 running, 3 stopping, 4 e-stop, 5 stopped";
        P_HARVEST p_harvest "W" None, true,
            "power the virtual structure's harvester load absorbs, c_h ẋ² (0 without one)";
    }
    truth {
        Y_TRUE y "m" None, false, "true bracket position";
        Y_C_TRUE y_c "m" None, false, "true cylinder position at mid-span";
        X_TRUE x "m" Some(1), false, "true in-line bracket position";
        X_C_TRUE x_c "m" Some(1), false, "true in-line cylinder position at mid-span";
        FLUID_LIFT_TRUE fluid_lift "N" None, true,
            "true fluid cross-flow force (the wake's, potential added mass excluded)";
        FLUID_DRAG_TRUE fluid_drag "N" None, true, "true fluid in-line force";
    }
}

/// One row of the table as Python reads it (`vivrig._core.CHANNELS`).
#[derive(serde::Serialize, schemars::JsonSchema)]
pub struct ChannelRow {
    pub name: &'static str,
    /// "channels" (what the rig measures and commands) or "truth" (what only a simulation knows).
    pub group: &'static str,
    /// "sensor", "loop" or "truth": who writes it.
    pub source: &'static str,
    pub unit: &'static str,
    pub axis: Option<usize>,
    pub compress: bool,
    pub description: &'static str,
}

/// The table, row by row in the order of a record's values.
pub fn table() -> Vec<ChannelRow> {
    CHANNELS
        .iter()
        .map(|c| ChannelRow {
            name: c.name,
            group: c.group.name(),
            source: c.source.name(),
            unit: c.unit,
            axis: c.axis,
            compress: c.compress,
            description: c.description,
        })
        .collect()
}

impl Sensors {
    /// The measured position of an axis: 0 cross-flow (y), 1 in-line (x).
    #[inline]
    pub fn position(&self, axis: usize) -> f64 {
        if axis == 0 {
            self.y
        } else {
            self.x
        }
    }
}

impl SensorChannel {
    pub fn from_name(name: &str) -> Result<Self> {
        SensorChannel::ALL
            .iter()
            .copied()
            .find(|c| c.name() == name)
            .ok_or_else(|| {
                let names: Vec<&str> = SensorChannel::ALL.iter().map(|c| c.name()).collect();
                Error::invalid(format!(
                    "unknown sensor channel '{name}'; allowed: {}",
                    names.join(", ")
                ))
            })
    }
}

impl<'de> serde::Deserialize<'de> for SensorChannel {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = String::deserialize(d)?;
        SensorChannel::from_name(&name).map_err(serde::de::Error::custom)
    }
}

impl serde::Serialize for SensorChannel {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl schemars::JsonSchema for SensorChannel {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "SensorChannel".into()
    }

    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        let names: Vec<&str> = SensorChannel::ALL.iter().map(|c| c.name()).collect();
        schemars::json_schema!({
            "type": "string",
            "enum": names,
            "description": "a sensor channel of the channel table"
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_s_indices_sensors_and_truth_agree_with_its_rows() {
        assert_eq!(CHANNELS[idx::T].name, "t");
        assert_eq!(CHANNELS[idx::LIFT].name, "lift");
        assert_eq!(
            (CHANNELS[idx::Y_TRUE].name, CHANNELS[idx::Y_TRUE].group),
            ("y", Group::Truth)
        );
        let s = Sensors {
            seq: 1,
            y: 1.0,
            x: 2.0,
            lift_a: 3.0,
            lift_b: 4.0,
            drag: 5.0,
            u: 6.0,
        };
        let mut rec = [0.0; N_CHANNELS];
        s.log(&mut rec);
        for ch in SensorChannel::ALL {
            let i = CHANNELS
                .iter()
                .position(|c| c.name == ch.name() && c.source == Source::Sensor)
                .unwrap();
            let mut copy = s;
            assert_eq!(rec[i], *ch.slot(&mut copy), "{}", ch.name());
        }
        for (i, a) in CHANNELS.iter().enumerate() {
            for b in &CHANNELS[i + 1..] {
                assert!((a.name, a.group) != (b.name, b.group), "{} twice", a.name);
            }
        }
        assert!(SensorChannel::from_name("position")
            .unwrap_err()
            .to_string()
            .contains("allowed: y, x, lift_a"));
    }
}
