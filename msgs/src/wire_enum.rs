//! `wire_enum!`: the typed `u32` codes of the messages.

/// A typed value carried as a `u32` code on the wire. Shared memory and
/// datagrams hold the code (any `u32` a peer writes is a valid message);
/// code reads it back with [`TryFrom`], and an unknown code is an error,
/// never undefined behaviour. One table per type: code, name.
macro_rules! wire_enum {
    ($(#[$m:meta])* $t:ident { $($(#[$vm:meta])* $v:ident = $code:literal, $name:literal;)+ }) => {
        $(#[$m])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum $t { $($(#[$vm])* $v),+ }
        impl $t {
            /// Every value, in code order.
            pub const ALL: &'static [$t] = &[$($t::$v),+];
            /// The wire code.
            pub const fn code(self) -> u32 {
                match self { $($t::$v => $code),+ }
            }
            /// The name operators read (logs, monitor, recordings).
            pub const fn name(self) -> &'static str {
                match self { $($t::$v => $name),+ }
            }
            /// The value named `name` (its [`name`](Self::name)), if any.
            pub fn from_name(name: &str) -> Option<Self> {
                Self::ALL.iter().copied().find(|v| v.name() == name)
            }
            /// The name of a wire code ("?" if unknown).
            pub fn name_of(code: u32) -> &'static str {
                Self::try_from(code).map(|v| v.name()).unwrap_or("?")
            }
        }
        impl TryFrom<u32> for $t {
            type Error = u32;
            fn try_from(code: u32) -> Result<Self, u32> {
                match code { $($code => Ok($t::$v),)+ other => Err(other) }
            }
        }
        impl std::fmt::Display for $t {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.name())
            }
        }
    };
}
