//! Typed physical quantities for scene files.
//!
//! Every quantity in a scene file can be written either as a plain TOML
//! number, which is taken to be in SI units, or as a string
//! `"<number> <unit>"` (the space is optional, so `"2mm"` works too):
//!
//! ```toml
//! radius    = 0.002          # metres
//! radius    = "2 mm"         # the same
//! density   = 2650           # integers are fine
//! density   = "2.65 g/cm^3"
//! k_n       = "1e6 Pa"       # exponents are fine
//! ```
//!
//! Values are converted to SI when they are read and stored as `f64` in SI;
//! serialising writes the plain SI number back.
//!
//! Reading fails, with a message that names the expected dimension and shows
//! how to write the value, when
//!
//! * the unit belongs to another dimension (`"2000 kg/m^3"` for a length),
//! * the unit is unknown (the message lists the accepted units),
//! * the value is not finite (TOML allows `nan` and `inf`),
//! * a [`Positive`] value is `<= 0` or a [`NonNegative`] value is `< 0`.
//!
//! Because these checks run inside serde, the `toml` crate attaches the line,
//! column and source snippet (which shows the key) to the error, e.g.
//!
//! ```text
//! TOML parse error at line 3, column 10
//!   |
//! 3 | radius = "2000 kg/m^3"
//!   |          ^^^^^^^^^^^^^
//! expected a length (SI unit m), got "2000 kg/m^3": kg/m^3 is a density; write e.g. 0.05 or "5 cm"
//! ```
//!
//! The same parsing is available outside serde through [`std::str::FromStr`]
//! (`"5 cm".parse::<Length>()`).

use std::fmt;
use std::marker::PhantomData;
use std::str::FromStr;

use serde::de::{self, Deserializer, Visitor};
use serde::{Deserialize, Serialize, Serializer};

/// A physical quantity stored as an `f64` in SI units.
///
/// Implemented by every quantity type of this module; [`Positive`] and
/// [`NonNegative`] are generic over it.
pub trait Quantity: Copy {
    /// Name of the dimension, lower case, as used in messages (e.g. `"length"`).
    const NAME: &'static str;
    /// The SI unit the value is stored in (e.g. `"m"`); empty for
    /// [`Dimensionless`].
    const SI_UNIT: &'static str;
    /// Accepted unit spellings and the factor that converts a value in that
    /// unit to SI.
    const UNITS: &'static [(&'static str, f64)];
    /// An example plain number (in SI) used in error messages.
    const EXAMPLE_SI: &'static str;
    /// An example value with a unit used in error messages, without quotes.
    const EXAMPLE_WITH_UNIT: &'static str;
    /// Builds the quantity from a value in SI units (not checked).
    fn from_si(value: f64) -> Self;
    /// The value in SI units.
    fn si(self) -> f64;
}

/// What went wrong while reading a quantity; see [`UnitError::kind`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UnitErrorKind {
    /// The text does not start with a number.
    NotANumber,
    /// The unit is not known for any dimension.
    UnknownUnit,
    /// The unit is known but belongs to another dimension.
    WrongDimension,
    /// The value is NaN or infinite.
    NonFinite,
    /// A [`Positive`] value is zero or negative.
    NotPositive,
    /// A [`NonNegative`] value is negative.
    Negative,
}

/// Error from reading a quantity; its `Display` is the full, user-facing
/// message (dimension expected, what was given, how to fix it).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct UnitError {
    kind: UnitErrorKind,
    message: String,
}

impl UnitError {
    /// The category of the error.
    pub fn kind(&self) -> UnitErrorKind {
        self.kind
    }

    /// The user-facing message (same as `Display`).
    pub fn message(&self) -> &str {
        &self.message
    }
}

macro_rules! quantity {
    (
        $(#[$meta:meta])*
        $ty:ident, $name:literal, $si:literal, $ex_si:literal, $ex_unit:literal,
        [$(($unit:literal, $factor:expr)),* $(,)?]
    ) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, PartialEq, PartialOrd, Default)]
        pub struct $ty(pub f64);

        impl $ty {
            /// The value in SI units.
            pub fn si(self) -> f64 {
                self.0
            }
        }

        impl Quantity for $ty {
            const NAME: &'static str = $name;
            const SI_UNIT: &'static str = $si;
            const UNITS: &'static [(&'static str, f64)] = &[$(($unit, $factor)),*];
            const EXAMPLE_SI: &'static str = $ex_si;
            const EXAMPLE_WITH_UNIT: &'static str = $ex_unit;
            fn from_si(value: f64) -> Self {
                $ty(value)
            }
            fn si(self) -> f64 {
                self.0
            }
        }

        impl Serialize for $ty {
            fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
                serializer.serialize_f64(self.0)
            }
        }

        impl<'de> Deserialize<'de> for $ty {
            fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
                deserializer.deserialize_any(QuantityVisitor::<$ty>::new(Bound::Any))
            }
        }

        impl FromStr for $ty {
            type Err = UnitError;
            fn from_str(s: &str) -> Result<Self, UnitError> {
                parse(Input::Str(s), Bound::Any)
            }
        }

        impl fmt::Display for $ty {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(&with_si_unit::<$ty>(self.0))
            }
        }
    };
}

quantity!(
    /// A length, stored in metres (m).
    ///
    /// Units: `m`, `cm`, `mm`, `um` / `µm`, `km`.
    Length, "length", "m", "0.05", "5 cm",
    [("m", 1.0), ("cm", 1e-2), ("mm", 1e-3), ("um", 1e-6), ("µm", 1e-6), ("km", 1e3)]
);

quantity!(
    /// A time (duration), stored in seconds (s).
    ///
    /// Units: `s`, `ms`, `us` / `µs`, `min`, `h`.
    Time, "time", "s", "1e-5", "10 us",
    [("s", 1.0), ("ms", 1e-3), ("us", 1e-6), ("µs", 1e-6), ("min", 60.0), ("h", 3600.0)]
);

quantity!(
    /// A mass, stored in kilograms (kg).
    ///
    /// Units: `kg`, `g`.
    Mass, "mass", "kg", "0.001", "1 g",
    [("kg", 1.0), ("g", 1e-3)]
);

quantity!(
    /// A (mass) density, stored in kilograms per cubic metre (kg/m^3).
    ///
    /// Units: `kg/m^3`, `kg/m3`, `g/cm^3`, `g/cm3`.
    Density, "density", "kg/m^3", "2650", "2.65 g/cm^3",
    [("kg/m^3", 1.0), ("kg/m3", 1.0), ("g/cm^3", 1e3), ("g/cm3", 1e3)]
);

quantity!(
    /// A pressure, stored in pascals (Pa).
    ///
    /// Also used for the normal and tangential stiffnesses `k_n`, `k_t` of the
    /// Hertzian contact law (LAMMPS Hertz units) and for the cohesion energy
    /// density.
    ///
    /// Units: `Pa`, `kPa`, `MPa`, `GPa`, `N/m^2`.
    Pressure, "pressure", "Pa", "1e6", "1 MPa",
    [("Pa", 1.0), ("kPa", 1e3), ("MPa", 1e6), ("GPa", 1e9), ("N/m^2", 1.0)]
);

quantity!(
    /// A velocity (speed), stored in metres per second (m/s).
    ///
    /// Units: `m/s`, `cm/s`, `mm/s`, `km/h`.
    Velocity, "velocity", "m/s", "0.5", "50 cm/s",
    [("m/s", 1.0), ("cm/s", 1e-2), ("mm/s", 1e-3), ("km/h", 1.0 / 3.6)]
);

quantity!(
    /// An acceleration, stored in metres per second squared (m/s^2).
    ///
    /// Units: `m/s^2`, `m/s2`, `g0` (standard gravity, 9.80665 m/s^2).
    Acceleration, "acceleration", "m/s^2", "9.81", "1 g0",
    [("m/s^2", 1.0), ("m/s2", 1.0), ("g0", 9.80665)]
);

quantity!(
    /// A dynamic viscosity, stored in pascal seconds (Pa s).
    ///
    /// Units: `Pa s`, `Pa*s`, `Pa.s`, `mPa s`, `cP`.
    DynViscosity, "dynamic viscosity", "Pa s", "1e-3", "1 mPa s",
    [("Pa s", 1.0), ("Pa*s", 1.0), ("Pa.s", 1.0), ("mPa s", 1e-3), ("cP", 1e-3)]
);

quantity!(
    /// A granular damping coefficient, stored in 1/(m s) (the units of the
    /// LAMMPS granular `gamma_n`, `gamma_t`).
    ///
    /// Units: `1/(m*s)`, `1/(m s)`, `1/m/s`, `m^-1 s^-1`.
    DampingCoeff, "damping coefficient", "1/(m s)", "50", "50 1/(m*s)",
    [("1/(m*s)", 1.0), ("1/(m s)", 1.0), ("1/m/s", 1.0), ("m^-1 s^-1", 1.0)]
);

quantity!(
    /// A spring stiffness (force per length), stored in newtons per metre (N/m): the k_n, k_t of
    /// the Hooke contact law (LAMMPS `gran/hooke/history`).
    ///
    /// Units: `N/m`, `kN/m`, `MN/m`.
    Stiffness, "stiffness", "N/m", "1e6", "1e6 N/m",
    [("N/m", 1.0), ("kN/m", 1e3), ("MN/m", 1e6)]
);

quantity!(
    /// A rate (per time), stored in 1/s: the γ_n, γ_t of the Hooke contact law (LAMMPS
    /// `gran/hooke/history`).
    ///
    /// Units: `1/s`, `s^-1`.
    Rate, "rate", "1/s", "50", "50 1/s",
    [("1/s", 1.0), ("s^-1", 1.0)]
);

quantity!(
    /// A dimensionless number (ratio, coefficient of friction or restitution,
    /// Poisson's ratio, ...).
    ///
    /// Accepts only a plain number or a string holding a number without unit.
    Dimensionless, "dimensionless number", "", "0.3", "0.3",
    []
);

/// Every dimension with its unit table, used to say which dimension a
/// wrongly used unit belongs to.
const ALL_DIMENSIONS: &[(&str, &[(&str, f64)])] = &[
    (Length::NAME, Length::UNITS),
    (Time::NAME, Time::UNITS),
    (Mass::NAME, Mass::UNITS),
    (Density::NAME, Density::UNITS),
    (Pressure::NAME, Pressure::UNITS),
    (Velocity::NAME, Velocity::UNITS),
    (Acceleration::NAME, Acceleration::UNITS),
    (DynViscosity::NAME, DynViscosity::UNITS),
    (DampingCoeff::NAME, DampingCoeff::UNITS),
    (Stiffness::NAME, Stiffness::UNITS),
    (Rate::NAME, Rate::UNITS),
];

/// A value whose dimension depends on another field: `A` or `B`, as written. The contact
/// constants are the example: k_n is a pressure (`A` = [`Pressure`]) under the Hertz law and a
/// stiffness (`B` = [`Stiffness`]) under the Hooke law, and the scene's `material.normal` says
/// which. Reading accepts a plain number (SI of whichever applies) or a string in a unit of
/// either dimension, and remembers which; the scene builder then refuses a unit that does not
/// fit the law, naming the field ([`EitherUnit::dimension`]). Finiteness and the sign bound
/// (`> 0` with `POSITIVE`, else `≥ 0`) are checked while reading, as for [`Positive`].
#[derive(Clone, Debug, PartialEq)]
pub struct EitherUnit<A, B, const POSITIVE: bool> {
    si: f64,
    /// The dimension name of the unit written (`None`: a plain number or no unit).
    dimension: Option<&'static str>,
    /// The value as written (for messages).
    text: String,
    _q: PhantomData<(A, B)>,
}

impl<A: Quantity, B: Quantity, const POSITIVE: bool> EitherUnit<A, B, POSITIVE> {
    /// The value in SI units of the dimension it was written in (or of the one that applies,
    /// for a plain number).
    pub fn si(&self) -> f64 {
        self.si
    }

    /// The dimension the value was written in: `Some(A::NAME)`, `Some(B::NAME)`, or `None` for a
    /// plain number.
    pub fn dimension(&self) -> Option<&'static str> {
        self.dimension
    }

    /// The value as written in the file (a number or a quoted string).
    pub fn text(&self) -> &str {
        &self.text
    }

    fn bound() -> Bound {
        if POSITIVE {
            Bound::Positive
        } else {
            Bound::NonNegative
        }
    }

    fn read(input: Input<'_>) -> Result<Self, UnitError> {
        let text = input.to_string();
        if let Input::Num(v) = input {
            let q = check_value::<A>(v, &input, Self::bound())?;
            return Ok(Self {
                si: q.si(),
                dimension: None,
                text,
                _q: PhantomData,
            });
        }
        let unit_given = match &input {
            Input::Str(s) => split_number(s).is_some_and(|(_, u)| !u.is_empty()),
            Input::Num(_) => false,
        };
        let first = parse::<A>(
            match &input {
                Input::Str(s) => Input::Str(s),
                Input::Num(v) => Input::Num(*v),
            },
            Self::bound(),
        );
        let wrong_unit = |e: &UnitError| {
            matches!(
                e.kind(),
                UnitErrorKind::WrongDimension | UnitErrorKind::UnknownUnit
            )
        };
        match first {
            Ok(q) => Ok(Self {
                si: q.si(),
                dimension: unit_given.then_some(A::NAME),
                text,
                _q: PhantomData,
            }),
            Err(ea) if wrong_unit(&ea) => match parse::<B>(input, Self::bound()) {
                Ok(q) => Ok(Self {
                    si: q.si(),
                    dimension: Some(B::NAME),
                    text,
                    _q: PhantomData,
                }),
                Err(eb) if wrong_unit(&eb) => Err(UnitError {
                    kind: ea.kind(),
                    message: format!(
                        "{} (or, where the field's law takes one, {} {} in {}, e.g. \"{}\")",
                        ea.message(),
                        article(B::NAME),
                        B::NAME,
                        B::SI_UNIT,
                        B::EXAMPLE_WITH_UNIT
                    ),
                }),
                Err(eb) => Err(eb),
            },
            Err(ea) => Err(ea),
        }
    }
}

impl<A: Quantity, B: Quantity, const POSITIVE: bool> Serialize for EitherUnit<A, B, POSITIVE> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_f64(self.si)
    }
}

struct EitherVisitor<A, B, const POSITIVE: bool>(PhantomData<(A, B)>);

impl<A: Quantity, B: Quantity, const POSITIVE: bool> Visitor<'_> for EitherVisitor<A, B, POSITIVE> {
    type Value = EitherUnit<A, B, POSITIVE>;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} {} or {} {}: a number in SI or a string like \"{}\" or \"{}\"",
            article(A::NAME),
            A::NAME,
            article(B::NAME),
            B::NAME,
            A::EXAMPLE_WITH_UNIT,
            B::EXAMPLE_WITH_UNIT
        )
    }

    fn visit_f64<E: de::Error>(self, v: f64) -> Result<Self::Value, E> {
        EitherUnit::read(Input::Num(v)).map_err(E::custom)
    }

    fn visit_i64<E: de::Error>(self, v: i64) -> Result<Self::Value, E> {
        self.visit_f64(v as f64)
    }

    fn visit_u64<E: de::Error>(self, v: u64) -> Result<Self::Value, E> {
        self.visit_f64(v as f64)
    }

    fn visit_str<E: de::Error>(self, v: &str) -> Result<Self::Value, E> {
        EitherUnit::read(Input::Str(v)).map_err(E::custom)
    }
}

impl<'de, A: Quantity, B: Quantity, const POSITIVE: bool> Deserialize<'de>
    for EitherUnit<A, B, POSITIVE>
{
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        deserializer.deserialize_any(EitherVisitor::<A, B, POSITIVE>(PhantomData))
    }
}

/// A quantity that is strictly greater than zero (checked when built or
/// read). Reads and writes exactly like the inner quantity.
#[derive(Clone, Copy, Debug, PartialEq, PartialOrd)]
pub struct Positive<T>(T);

/// A quantity that is greater than or equal to zero (checked when built or
/// read). Reads and writes exactly like the inner quantity.
#[derive(Clone, Copy, Debug, PartialEq, PartialOrd, Default)]
pub struct NonNegative<T>(T);

impl<T: Quantity> Positive<T> {
    /// Wraps `value`, failing unless it is finite and `> 0`.
    pub fn new(value: T) -> Result<Self, UnitError> {
        check_value::<T>(value.si(), &Input::Num(value.si()), Bound::Positive).map(Positive)
    }

    /// The inner quantity.
    pub fn get(self) -> T {
        self.0
    }

    /// The value in SI units.
    pub fn si(self) -> f64 {
        self.0.si()
    }
}

impl<T: Quantity> NonNegative<T> {
    /// Wraps `value`, failing unless it is finite and `>= 0`.
    pub fn new(value: T) -> Result<Self, UnitError> {
        check_value::<T>(value.si(), &Input::Num(value.si()), Bound::NonNegative).map(NonNegative)
    }

    /// The inner quantity.
    pub fn get(self) -> T {
        self.0
    }

    /// The value in SI units.
    pub fn si(self) -> f64 {
        self.0.si()
    }
}

macro_rules! wrapper_impls {
    ($wrapper:ident, $bound:expr) => {
        impl<T: Quantity> Serialize for $wrapper<T> {
            fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
                serializer.serialize_f64(self.0.si())
            }
        }

        impl<'de, T: Quantity> Deserialize<'de> for $wrapper<T> {
            fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
                deserializer
                    .deserialize_any(QuantityVisitor::<T>::new($bound))
                    .map($wrapper)
            }
        }

        impl<T: Quantity> FromStr for $wrapper<T> {
            type Err = UnitError;
            fn from_str(s: &str) -> Result<Self, UnitError> {
                parse::<T>(Input::Str(s), $bound).map($wrapper)
            }
        }

        impl<T: Quantity> fmt::Display for $wrapper<T> {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(&with_si_unit::<T>(self.0.si()))
            }
        }
    };
}

wrapper_impls!(Positive, Bound::Positive);
wrapper_impls!(NonNegative, Bound::NonNegative);

// ---------------------------------------------------------------------------
// Parsing
// ---------------------------------------------------------------------------

/// Sign constraint applied after conversion to SI.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Bound {
    Any,
    Positive,
    NonNegative,
}

/// The raw value as written in the scene file.
enum Input<'a> {
    Num(f64),
    Str(&'a str),
}

impl fmt::Display for Input<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Input::Num(v) => f.write_str(&fmt_number(*v)),
            Input::Str(s) => write!(f, "{s:?}"),
        }
    }
}

struct QuantityVisitor<Q> {
    bound: Bound,
    _quantity: PhantomData<Q>,
}

impl<Q> QuantityVisitor<Q> {
    fn new(bound: Bound) -> Self {
        QuantityVisitor {
            bound,
            _quantity: PhantomData,
        }
    }
}

impl<Q: Quantity> Visitor<'_> for QuantityVisitor<Q> {
    type Value = Q;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} {}: a number in SI or a string like \"{}\"",
            article(Q::NAME),
            Q::NAME,
            Q::EXAMPLE_WITH_UNIT
        )
    }

    fn visit_f64<E: de::Error>(self, v: f64) -> Result<Q, E> {
        parse(Input::Num(v), self.bound).map_err(E::custom)
    }

    fn visit_i64<E: de::Error>(self, v: i64) -> Result<Q, E> {
        self.visit_f64(v as f64)
    }

    fn visit_u64<E: de::Error>(self, v: u64) -> Result<Q, E> {
        self.visit_f64(v as f64)
    }

    fn visit_str<E: de::Error>(self, v: &str) -> Result<Q, E> {
        parse(Input::Str(v), self.bound).map_err(E::custom)
    }
}

/// "a" or "an" before a dimension name in messages.
pub fn article(name: &str) -> &'static str {
    match name.chars().next() {
        Some('a' | 'e' | 'i' | 'o' | 'u') => "an",
        _ => "a",
    }
}

/// Formats a number compactly: plain for moderate magnitudes, exponent form
/// (`1e6`, `1e-5`) otherwise.
fn fmt_number(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 || !v.is_finite() || (1e-3..1e6).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

fn with_si_unit<Q: Quantity>(v: f64) -> String {
    if Q::SI_UNIT.is_empty() {
        fmt_number(v)
    } else {
        format!("{} {}", fmt_number(v), Q::SI_UNIT)
    }
}

/// `expected a length (SI unit m), got "..."`
fn expected<Q: Quantity>(input: &Input<'_>) -> String {
    let unit = if Q::SI_UNIT.is_empty() {
        "no unit".to_string()
    } else {
        format!("SI unit {}", Q::SI_UNIT)
    };
    format!(
        "expected {} {} ({unit}), got {input}",
        article(Q::NAME),
        Q::NAME
    )
}

/// `write e.g. 0.05 or "5 cm"`
fn hint<Q: Quantity>() -> String {
    format!(
        "write e.g. {} or \"{}\"",
        Q::EXAMPLE_SI,
        Q::EXAMPLE_WITH_UNIT
    )
}

fn error<Q: Quantity>(kind: UnitErrorKind, input: &Input<'_>, what: &str) -> UnitError {
    UnitError {
        kind,
        message: format!("{}: {what}; {}", expected::<Q>(input), hint::<Q>()),
    }
}

/// Canonical spelling of a unit: surrounding whitespace removed, inner
/// whitespace runs collapsed to one space, Greek mu mapped to the micro sign.
fn normalize_unit(unit: &str) -> String {
    unit.split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
        .replace('\u{3bc}', "\u{b5}")
}

/// Splits `"<number><ws?><unit>"` into the number and the (trimmed) unit.
fn split_number(s: &str) -> Option<(f64, &str)> {
    let s = s.trim();
    // Separated by whitespace: the first word is the number (this also
    // catches "nan", "inf" so they get the non-finite message).
    let (first, rest) = match s.find(char::is_whitespace) {
        Some(i) => (&s[..i], &s[i..]),
        None => (s, ""),
    };
    if let Ok(v) = first.parse::<f64>() {
        return Some((v, rest.trim()));
    }
    // Glued together ("2mm", "1e6Pa"): the longest prefix made of number
    // characters that parses as a number.
    let scan = s
        .find(|c: char| !(c.is_ascii_digit() || matches!(c, '.' | '+' | '-' | 'e' | 'E')))
        .unwrap_or(s.len());
    (1..=scan).rev().find_map(|end| {
        let rest = &s[end..];
        let glued_number = rest.starts_with(|c: char| c.is_ascii_digit() || c == '.');
        match s[..end].parse::<f64>() {
            Ok(v) if !glued_number => Some((v, rest.trim())),
            _ => None,
        }
    })
}

fn parse<Q: Quantity>(input: Input<'_>, bound: Bound) -> Result<Q, UnitError> {
    let si = match input {
        Input::Num(v) => v,
        Input::Str(s) => {
            let Some((number, unit)) = split_number(s) else {
                return Err(error::<Q>(
                    UnitErrorKind::NotANumber,
                    &input,
                    "does not start with a number",
                ));
            };
            to_si(number, unit_factor::<Q>(&normalize_unit(unit), &input)?)
        }
    };
    check_value::<Q>(si, &input, bound)
}

/// Converts `number` to SI with `factor`. Sub-units with a factor of
/// exactly `1/n` (mm, us, g, ...) divide by `n`, so that `"5 us"` gives the
/// same `f64` as the literal `5e-6`.
fn to_si(number: f64, factor: f64) -> f64 {
    let inverse = 1.0 / factor;
    if factor < 1.0 && (inverse - inverse.round()).abs() < 1e-9 * inverse {
        number / inverse.round()
    } else {
        number * factor
    }
}

/// The factor converting `unit` (normalised) to SI for quantity `Q`.
fn unit_factor<Q: Quantity>(unit: &str, input: &Input<'_>) -> Result<f64, UnitError> {
    if unit.is_empty() {
        return Ok(1.0);
    }
    if let Some(&(_, factor)) = Q::UNITS.iter().find(|(u, _)| *u == unit) {
        return Ok(factor);
    }
    let other = ALL_DIMENSIONS
        .iter()
        .find(|(_, units)| units.iter().any(|(u, _)| *u == unit));
    Err(match other {
        Some((name, _)) => error::<Q>(
            UnitErrorKind::WrongDimension,
            input,
            &format!("{unit} is {} {name}", article(name)),
        ),
        None if Q::UNITS.is_empty() => error::<Q>(
            UnitErrorKind::UnknownUnit,
            input,
            &format!(
                "unknown unit {unit:?} ({} {} takes no unit)",
                article(Q::NAME),
                Q::NAME
            ),
        ),
        None => {
            let accepted: Vec<&str> = Q::UNITS.iter().map(|(u, _)| *u).collect();
            error::<Q>(
                UnitErrorKind::UnknownUnit,
                input,
                &format!(
                    "unknown unit {unit:?} (accepted units: {})",
                    accepted.join(", ")
                ),
            )
        }
    })
}

/// Checks finiteness and the sign bound of a value already in SI.
fn check_value<Q: Quantity>(si: f64, input: &Input<'_>, bound: Bound) -> Result<Q, UnitError> {
    if !si.is_finite() {
        return Err(error::<Q>(
            UnitErrorKind::NonFinite,
            input,
            "must be a finite number",
        ));
    }
    let got = match input {
        Input::Num(_) => with_si_unit::<Q>(si),
        Input::Str(s) => format!("{s:?} = {}", with_si_unit::<Q>(si)),
    };
    let (kind, rule, why) = match bound {
        Bound::Positive if si <= 0.0 => (
            UnitErrorKind::NotPositive,
            "> 0",
            format!("{} {} that is not positive", article(Q::NAME), Q::NAME),
        ),
        Bound::NonNegative if si < 0.0 => (
            UnitErrorKind::Negative,
            ">= 0",
            format!("a negative {}", Q::NAME),
        ),
        _ => return Ok(Q::from_si(si)),
    };
    Err(UnitError {
        kind,
        message: format!(
            "{} must be {rule}, got {got} ({why} makes no physical sense); {}",
            Q::NAME,
            hint::<Q>()
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p<Q: Quantity + FromStr<Err = UnitError>>(s: &str) -> f64 {
        s.parse::<Q>().unwrap_or_else(|e| panic!("{s:?}: {e}")).si()
    }

    fn err<Q: Quantity + FromStr<Err = UnitError> + fmt::Debug>(s: &str) -> UnitError {
        s.parse::<Q>().expect_err(s)
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * a.abs().max(b.abs())
    }

    macro_rules! assert_close {
        ($a:expr, $b:expr) => {{
            let (a, b) = ($a, $b);
            assert!(close(a, b), "{a} != {b}");
        }};
    }

    /// Deserialises `value = <toml>` into a quantity of type `T`.
    fn from_toml<T: for<'de> Deserialize<'de>>(value: &str) -> Result<T, toml::de::Error> {
        #[derive(Deserialize)]
        struct One<T> {
            value: T,
        }
        toml::from_str::<One<T>>(&format!("value = {value}")).map(|o| o.value)
    }

    #[test]
    fn length_units() {
        assert_close!(p::<Length>("5 cm"), 0.05);
        assert_close!(p::<Length>("2mm"), 0.002);
        assert_close!(p::<Length>("3 m"), 3.0);
        assert_close!(p::<Length>("7 um"), 7e-6);
        assert_close!(p::<Length>("7 µm"), 7e-6);
        assert_close!(p::<Length>("7 \u{3bc}m"), 7e-6); // Greek mu
        assert_close!(p::<Length>("1.5 km"), 1500.0);
        assert_close!(p::<Length>("  1e-3   m "), 1e-3);
        assert_close!(p::<Length>("2.5E2mm"), 0.25);
        assert_close!(p::<Length>("-4 cm"), -0.04);
        assert_close!(p::<Length>("0.25"), 0.25);
    }

    #[test]
    fn time_units() {
        assert_close!(p::<Time>("2 s"), 2.0);
        assert_close!(p::<Time>("5 ms"), 5e-3);
        assert_close!(p::<Time>("10 us"), 1e-5);
        assert_close!(p::<Time>("10µs"), 1e-5);
        assert_close!(p::<Time>("2 min"), 120.0);
        assert_close!(p::<Time>("1.5 h"), 5400.0);
    }

    #[test]
    fn mass_units() {
        assert_close!(p::<Mass>("2 kg"), 2.0);
        assert_close!(p::<Mass>("3 g"), 3e-3);
    }

    #[test]
    fn density_units() {
        for s in ["2650 kg/m^3", "2650 kg/m3", "2.65 g/cm^3", "2.65 g/cm3"] {
            assert_close!(p::<Density>(s), 2650.0);
        }
    }

    #[test]
    fn pressure_units() {
        assert_close!(p::<Pressure>("1e6 Pa"), 1e6);
        assert_close!(p::<Pressure>("1e6Pa"), 1e6);
        assert_close!(p::<Pressure>("3 kPa"), 3e3);
        assert_close!(p::<Pressure>("2 MPa"), 2e6);
        assert_close!(p::<Pressure>("70 GPa"), 7e10);
        assert_close!(p::<Pressure>("5 N/m^2"), 5.0);
    }

    #[test]
    fn velocity_units() {
        assert_close!(p::<Velocity>("2 m/s"), 2.0);
        assert_close!(p::<Velocity>("50 cm/s"), 0.5);
        assert_close!(p::<Velocity>("5 mm/s"), 5e-3);
        assert_close!(p::<Velocity>("36 km/h"), 10.0);
    }

    #[test]
    fn acceleration_units() {
        assert_close!(p::<Acceleration>("9.81 m/s^2"), 9.81);
        assert_close!(p::<Acceleration>("9.81 m/s2"), 9.81);
        assert_close!(p::<Acceleration>("1 g0"), 9.80665);
        assert_close!(p::<Acceleration>("-2g0"), -2.0 * 9.80665);
    }

    #[test]
    fn viscosity_units() {
        for s in [
            "1e-3 Pa s",
            "1e-3 Pa*s",
            "1e-3 Pa.s",
            "1 mPa s",
            "1 cP",
            "1e-3 Pa   s",
        ] {
            assert_close!(p::<DynViscosity>(s), 1e-3);
        }
    }

    #[test]
    fn damping_units() {
        for s in ["50 1/(m*s)", "50 1/(m s)", "50 1/m/s", "50 m^-1 s^-1", "50"] {
            assert_close!(p::<DampingCoeff>(s), 50.0);
        }
    }

    #[test]
    fn dimensionless() {
        assert_close!(p::<Dimensionless>("0.3"), 0.3);
        assert_close!(p::<Dimensionless>(" 1e-2 "), 0.01);
        assert_close!(from_toml::<Dimensionless>("0.5").unwrap().si(), 0.5);
        assert_close!(from_toml::<Dimensionless>("1").unwrap().si(), 1.0);
        assert_close!(from_toml::<Dimensionless>("\"0.5\"").unwrap().si(), 0.5);

        let e = err::<Dimensionless>("0.3 m");
        assert_eq!(e.kind(), UnitErrorKind::WrongDimension);
        assert!(e.to_string().contains("m is a length"), "{e}");
        let e = err::<Dimensionless>("30 %");
        assert_eq!(e.kind(), UnitErrorKind::UnknownUnit);
        assert_eq!(
            e.to_string(),
            "expected a dimensionless number (no unit), got \"30 %\": unknown unit \"%\" \
             (a dimensionless number takes no unit); write e.g. 0.3 or \"0.3\""
        );
    }

    #[test]
    fn wrong_dimension() {
        let e = err::<Length>("2000 kg/m^3");
        assert_eq!(e.kind(), UnitErrorKind::WrongDimension);
        assert_eq!(
            e.to_string(),
            "expected a length (SI unit m), got \"2000 kg/m^3\": kg/m^3 is a density; \
             write e.g. 0.05 or \"5 cm\""
        );
        let e = err::<Pressure>("5 mm");
        assert!(
            e.to_string()
                .starts_with("expected a pressure (SI unit Pa)"),
            "{e}"
        );
        assert!(e.to_string().contains("mm is a length"), "{e}");
        let e = err::<Velocity>("9.81 m/s^2");
        assert!(e.to_string().contains("m/s^2 is an acceleration"), "{e}");
        let e = err::<Acceleration>("1 m/s");
        assert!(
            e.to_string()
                .starts_with("expected an acceleration (SI unit m/s^2)"),
            "{e}"
        );
        assert!(e.to_string().contains("m/s is a velocity"), "{e}");
        assert_eq!(err::<Mass>("1 s").kind(), UnitErrorKind::WrongDimension);
        assert_eq!(err::<Time>("1 m").kind(), UnitErrorKind::WrongDimension);
        assert_eq!(err::<Density>("1 g").kind(), UnitErrorKind::WrongDimension);
        assert_eq!(
            err::<DynViscosity>("1 Pa").kind(),
            UnitErrorKind::WrongDimension
        );
        assert_eq!(
            err::<DampingCoeff>("1 cP").kind(),
            UnitErrorKind::WrongDimension
        );
    }

    #[test]
    fn unknown_unit() {
        let e = err::<Length>("3 ft");
        assert_eq!(e.kind(), UnitErrorKind::UnknownUnit);
        assert_eq!(
            e.to_string(),
            "expected a length (SI unit m), got \"3 ft\": unknown unit \"ft\" \
             (accepted units: m, cm, mm, um, µm, km); write e.g. 0.05 or \"5 cm\""
        );
        // Units are case sensitive: mPa is not MPa.
        assert_eq!(err::<Pressure>("1 mpa").kind(), UnitErrorKind::UnknownUnit);
        let e = err::<Time>("1 sec");
        assert!(e.to_string().contains("s, ms, us, µs, min, h"), "{e}");
    }

    #[test]
    fn not_a_number() {
        for s in ["", "cm", "abc m", "1.2.3 m", ". m"] {
            let e = err::<Length>(s);
            assert_eq!(e.kind(), UnitErrorKind::NotANumber, "{s:?}: {e}");
            assert!(
                e.to_string().contains("does not start with a number"),
                "{e}"
            );
        }
    }

    #[test]
    fn non_finite() {
        for s in [
            "nan", "inf", "-inf", "inf m", "NaN cm", "1e400 m", "1e308 km",
        ] {
            let e = err::<Length>(s);
            assert_eq!(e.kind(), UnitErrorKind::NonFinite, "{s:?}: {e}");
            assert!(e.to_string().contains("must be a finite number"), "{e}");
        }
        for v in ["nan", "inf", "-inf", "+nan"] {
            let e = from_toml::<Length>(v).unwrap_err();
            assert!(e.to_string().contains("must be a finite number"), "{e}");
            assert!(e.to_string().contains("expected a length"), "{e}");
        }
        assert!(from_toml::<Positive<Pressure>>("inf").is_err());
        assert!(from_toml::<Dimensionless>("nan").is_err());
    }

    #[test]
    fn integers_and_floats_from_toml() {
        assert_close!(from_toml::<Density>("2000").unwrap().si(), 2000.0);
        assert_close!(from_toml::<Density>("-5").unwrap().si(), -5.0);
        assert_close!(from_toml::<Length>("0.05").unwrap().si(), 0.05);
        assert_close!(from_toml::<Length>("\"5 cm\"").unwrap().si(), 0.05);
        assert_close!(
            from_toml::<Positive<Pressure>>("1_000_000").unwrap().si(),
            1e6
        );
        assert_close!(from_toml::<NonNegative<Time>>("0").unwrap().si(), 0.0);
        // A TOML value of the wrong type is refused with the expectation.
        let e = from_toml::<Length>("true").unwrap_err();
        assert!(e.to_string().contains("a length"), "{e}");
    }

    #[test]
    fn positive_wrapper() {
        let k: Positive<Pressure> = "2 MPa".parse().unwrap();
        assert_eq!(k.get(), Pressure(2e6));
        assert_close!(k.si(), 2e6);

        let e = from_toml::<Positive<Pressure>>("-1e6").unwrap_err();
        assert!(
            e.to_string().contains(
                "pressure must be > 0, got -1e6 Pa (a pressure that is not positive makes no \
                 physical sense); write e.g. 1e6 or \"1 MPa\""
            ),
            "{e}"
        );
        let e = "-1 MPa".parse::<Positive<Pressure>>().unwrap_err();
        assert_eq!(e.kind(), UnitErrorKind::NotPositive);
        assert!(e.to_string().contains("got \"-1 MPa\" = -1e6 Pa"), "{e}");
        let e = "0 mm".parse::<Positive<Length>>().unwrap_err();
        assert_eq!(e.kind(), UnitErrorKind::NotPositive);
        assert!(
            e.to_string().contains("a length that is not positive"),
            "{e}"
        );
        // Unit errors still come first.
        assert_eq!(
            "-1 kg".parse::<Positive<Length>>().unwrap_err().kind(),
            UnitErrorKind::WrongDimension
        );

        assert!(Positive::new(Length(1e-3)).is_ok());
        assert!(Positive::new(Length(0.0)).is_err());
        assert!(Positive::new(Length(f64::NAN)).is_err());
        assert!(Positive::new(Dimensionless(-0.1)).is_err());
    }

    #[test]
    fn non_negative_wrapper() {
        let c: NonNegative<Pressure> = from_toml("0").unwrap();
        assert_eq!(c.get(), Pressure(0.0));
        assert_close!(
            from_toml::<NonNegative<DampingCoeff>>("\"20 1/(m s)\"")
                .unwrap()
                .si(),
            20.0
        );
        assert_eq!(NonNegative::<Length>::default().si(), 0.0);

        let e = "-2 cm".parse::<NonNegative<Length>>().unwrap_err();
        assert_eq!(e.kind(), UnitErrorKind::Negative);
        assert_eq!(
            e.to_string(),
            "length must be >= 0, got \"-2 cm\" = -0.02 m (a negative length makes no \
             physical sense); write e.g. 0.05 or \"5 cm\""
        );
        assert!(NonNegative::new(Time(0.0)).is_ok());
        assert!(NonNegative::new(Time(-1e-9)).is_err());
        assert!(NonNegative::new(Time(f64::INFINITY)).is_err());
    }

    #[test]
    fn serialize_as_plain_si_numbers() {
        #[derive(Serialize, Deserialize, Debug, PartialEq)]
        struct S {
            r: Length,
            k: Positive<Pressure>,
            c: NonNegative<Pressure>,
            mu: Dimensionless,
        }
        let s: S = toml::from_str("r = \"5 cm\"\nk = \"1 MPa\"\nc = 0\nmu = 0.5\n").unwrap();
        let out = toml::to_string(&s).unwrap();
        assert_eq!(out, "r = 0.05\nk = 1000000.0\nc = 0.0\nmu = 0.5\n");
        let back: S = toml::from_str(&out).unwrap();
        assert_eq!(back, s);
        assert_eq!(serde_json::to_string(&Length(0.05)).unwrap(), "0.05");
    }

    #[test]
    fn display() {
        assert_eq!(Length(0.05).to_string(), "0.05 m");
        assert_eq!(Pressure(1e9).to_string(), "1e9 Pa");
        assert_eq!(Dimensionless(0.3).to_string(), "0.3");
        assert_eq!(
            "5 us".parse::<Positive<Time>>().unwrap().to_string(),
            "5e-6 s"
        );
    }

    /// The error from `toml::from_str` carries the line, the source line
    /// (which shows the key) and our message.
    #[test]
    fn toml_error_has_line_and_field() {
        #[derive(Debug, Deserialize)]
        #[serde(deny_unknown_fields)]
        #[allow(dead_code)]
        struct Particle {
            density: Density,
            k_n: Positive<Pressure>,
            radius: Positive<Length>,
        }
        let src = "density = 2650\n\
                   k_n = \"1e6 Pa\"\n\
                   radius = \"2000 kg/m^3\"\n";
        let e = toml::from_str::<Particle>(src).unwrap_err();
        let text = e.to_string();
        println!("{text}");
        assert!(text.contains("line 3"), "{text}");
        assert!(text.contains("radius"), "{text}");
        assert!(
            text.contains(
                "expected a length (SI unit m), got \"2000 kg/m^3\": kg/m^3 is a density; \
                 write e.g. 0.05 or \"5 cm\""
            ),
            "{text}"
        );
        // The span points at the offending value on line 3.
        let span = e.span().expect("toml error has a span");
        assert_eq!(&src[span], "\"2000 kg/m^3\"");

        // A sign error is located the same way.
        let src = "density = 2650\nk_n = -1e6\nradius = \"1 mm\"\n";
        let text = toml::from_str::<Particle>(src).unwrap_err().to_string();
        println!("{text}");
        assert!(text.contains("line 2"), "{text}");
        assert!(text.contains("k_n"), "{text}");
        assert!(text.contains("pressure must be > 0, got -1e6 Pa"), "{text}");
    }
}
