//! The element kinds of a model file and their fields, as data (docs/model-file.md): each
//! field's name, unit, default and rule are written here once, and the parser, the dotted
//! parameter names, the refusals and the documentation all read them from here.

/// What a field's value must satisfy.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rule {
    /// Finite and > 0.
    Positive,
    /// Finite and ≥ 0.
    NonNegative,
    /// Finite, either sign (cross-coupled stiffness, a phase).
    Finite,
    /// +1 or −1.
    Sign,
    /// A whole number from 1 to the bound (not a sweep axis).
    Count(u32),
}

impl Rule {
    /// Why `v` breaks the rule, or `None`.
    pub fn refuses(self, v: f64) -> Option<String> {
        let ok = match self {
            Rule::Positive => v.is_finite() && v > 0.0,
            Rule::NonNegative => v.is_finite() && v >= 0.0,
            Rule::Finite => v.is_finite(),
            Rule::Sign => v == 1.0 || v == -1.0,
            Rule::Count(max) => v.fract() == 0.0 && (1.0..=max as f64).contains(&v),
        };
        (!ok).then(|| self.wanted())
    }

    fn wanted(self) -> String {
        match self {
            Rule::Positive => "must be finite and > 0".into(),
            Rule::NonNegative => "must be finite and ≥ 0".into(),
            Rule::Finite => "must be finite".into(),
            Rule::Sign => "must be +1 or -1".into(),
            Rule::Count(max) => format!("must be a whole number from 1 to {max}"),
        }
    }
}

/// One numeric field of an element kind.
#[derive(Clone, Copy, Debug)]
pub struct Field {
    pub name: &'static str,
    pub unit: &'static str,
    /// The value when the file leaves it out; `None`: required.
    pub default: Option<f64>,
    pub rule: Rule,
    pub doc: &'static str,
}

/// A key that sets several fields of one element to one value (`k` → `kxx`, `kyy`).
#[derive(Clone, Copy, Debug)]
pub struct Shorthand {
    pub name: &'static str,
    pub sets: &'static [&'static str],
}

/// A field whose value is one of a few words.
#[derive(Clone, Copy, Debug)]
pub struct Choice {
    pub name: &'static str,
    /// The words; the first is the default.
    pub words: &'static [&'static str],
    pub doc: &'static str,
}

/// How an element attaches to the nodes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Attach {
    /// `between = [a, b]`: two different nodes, or a node and `"ground"` (b only).
    Between,
    /// `node = "n"`: one node.
    Node,
}

/// The kinds of element.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Kind {
    Spring,
    Damper,
    BallBearing,
    Rub,
    Imbalance,
}

const fn field(
    name: &'static str,
    unit: &'static str,
    default: Option<f64>,
    rule: Rule,
    doc: &'static str,
) -> Field {
    Field {
        name,
        unit,
        default,
        rule,
        doc,
    }
}

const SPRING: &[Field] = &[
    field(
        "kxx",
        "N/m",
        Some(0.0),
        Rule::NonNegative,
        "x force per x deflection",
    ),
    field(
        "kyy",
        "N/m",
        Some(0.0),
        Rule::NonNegative,
        "y force per y deflection",
    ),
    field(
        "kxy",
        "N/m",
        Some(0.0),
        Rule::Finite,
        "x force per y deflection",
    ),
    field(
        "kyx",
        "N/m",
        Some(0.0),
        Rule::Finite,
        "y force per x deflection",
    ),
];
const DAMPER: &[Field] = &[
    field(
        "cxx",
        "N s/m",
        Some(0.0),
        Rule::NonNegative,
        "x force per x velocity",
    ),
    field(
        "cyy",
        "N s/m",
        Some(0.0),
        Rule::NonNegative,
        "y force per y velocity",
    ),
    field(
        "cxy",
        "N s/m",
        Some(0.0),
        Rule::Finite,
        "x force per y velocity",
    ),
    field(
        "cyx",
        "N s/m",
        Some(0.0),
        Rule::Finite,
        "y force per x velocity",
    ),
];
const BALL_BEARING: &[Field] = &[
    field("balls", "", None, Rule::Count(64), "number of balls Nb"),
    field("outer_race_radius", "m", None, Rule::Positive, "Ro"),
    field("inner_race_radius", "m", None, Rule::Positive, "Ri"),
    field(
        "clearance",
        "m",
        None,
        Rule::NonNegative,
        "radial clearance r0",
    ),
    field(
        "hertz",
        "N/m^1.5",
        None,
        Rule::Positive,
        "Hertz constant Cb",
    ),
    field(
        "cage_phase_deg",
        "deg",
        Some(0.0),
        Rule::Finite,
        "ball 1's angle at t = 0",
    ),
    field(
        "guard_deflection",
        "m",
        Some(0.0),
        Rule::NonNegative,
        "the RK4 guard's worst case: every ball this far past the clearance (0: the static loads)",
    ),
];
const RUB: &[Field] = &[
    field(
        "clearance",
        "m",
        None,
        Rule::NonNegative,
        "radial clearance δ",
    ),
    field(
        "kr",
        "N/m",
        None,
        Rule::NonNegative,
        "contact stiffness (0: no rub)",
    ),
    field(
        "f",
        "",
        Some(0.0),
        Rule::NonNegative,
        "friction coefficient",
    ),
    field(
        "friction_sign",
        "",
        Some(1.0),
        Rule::Sign,
        "+1: friction opposes a counter-clockwise spin",
    ),
    field(
        "contact_radius",
        "m",
        Some(0.0),
        Rule::NonNegative,
        "rotor radius R at the contact (sliding friction)",
    ),
    field(
        "slip_velocity",
        "m/s",
        Some(1e-3),
        Rule::Positive,
        "sliding speed below which friction is regularised (sliding friction)",
    ),
    field(
        "guard_penetration",
        "m",
        Some(0.0),
        Rule::NonNegative,
        "the RK4 guard's deepest contact for sliding friction's rolling damping",
    ),
];
const IMBALANCE: &[Field] = &[
    field(
        "me",
        "kg m",
        Some(0.0),
        Rule::NonNegative,
        "mass times eccentricity",
    ),
    field(
        "e",
        "m",
        Some(0.0),
        Rule::NonNegative,
        "eccentricity of the node's own mass (m·e = mass · e)",
    ),
    field(
        "phase_deg",
        "deg",
        Some(0.0),
        Rule::Finite,
        "angle of the heavy spot at t = 0",
    ),
];

impl Kind {
    pub const ALL: [Kind; 5] = [
        Kind::Spring,
        Kind::Damper,
        Kind::BallBearing,
        Kind::Rub,
        Kind::Imbalance,
    ];

    /// The word of `kind = "…"`.
    pub fn word(self) -> &'static str {
        match self {
            Kind::Spring => "spring",
            Kind::Damper => "damper",
            Kind::BallBearing => "ball_bearing",
            Kind::Rub => "rub",
            Kind::Imbalance => "imbalance",
        }
    }

    pub fn from_word(word: &str) -> Option<Kind> {
        Kind::ALL.into_iter().find(|k| k.word() == word)
    }

    /// The numeric fields, in the order an element stores its values.
    pub fn fields(self) -> &'static [Field] {
        match self {
            Kind::Spring => SPRING,
            Kind::Damper => DAMPER,
            Kind::BallBearing => BALL_BEARING,
            Kind::Rub => RUB,
            Kind::Imbalance => IMBALANCE,
        }
    }

    pub fn shorthands(self) -> &'static [Shorthand] {
        match self {
            Kind::Spring => &[Shorthand {
                name: "k",
                sets: &["kxx", "kyy"],
            }],
            Kind::Damper => &[Shorthand {
                name: "c",
                sets: &["cxx", "cyy"],
            }],
            _ => &[],
        }
    }

    pub fn choices(self) -> &'static [Choice] {
        match self {
            Kind::Rub => &[
                Choice {
                    name: "reference",
                    words: &["static", "geometric"],
                    doc: "δ measured from the static rotor − stator offset, or from the axis",
                },
                Choice {
                    name: "friction",
                    words: &["spin", "sliding"],
                    doc: "friction opposes the spin alone, or the sliding velocity at the contact",
                },
            ],
            _ => &[],
        }
    }

    pub fn attach(self) -> Attach {
        match self {
            Kind::Imbalance => Attach::Node,
            _ => Attach::Between,
        }
    }

    /// The index of field `name` in [`Kind::fields`].
    pub fn field_index(self, name: &str) -> Option<usize> {
        self.fields().iter().position(|f| f.name == name)
    }

    /// Every key an element of this kind may carry, as the refusals list them.
    pub fn keys(self) -> Vec<&'static str> {
        let mut keys = vec!["kind", "name"];
        keys.push(match self.attach() {
            Attach::Between => "between",
            Attach::Node => "node",
        });
        keys.extend(self.shorthands().iter().map(|s| s.name));
        keys.extend(self.fields().iter().map(|f| f.name));
        keys.extend(self.choices().iter().map(|c| c.name));
        keys
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_rule_refuses_at_its_edges() {
        assert!(Rule::Positive.refuses(1e-300).is_none());
        assert!(Rule::Positive.refuses(0.0).is_some());
        assert!(Rule::Positive.refuses(f64::INFINITY).is_some());
        assert!(Rule::NonNegative.refuses(0.0).is_none());
        assert!(Rule::NonNegative.refuses(-1e-300).is_some());
        assert!(Rule::NonNegative.refuses(f64::NAN).is_some());
        assert!(Rule::Finite.refuses(-5.0).is_none());
        assert!(Rule::Finite.refuses(f64::NEG_INFINITY).is_some());
        assert!(Rule::Sign.refuses(-1.0).is_none());
        assert!(Rule::Sign.refuses(1.0).is_none());
        assert!(Rule::Sign.refuses(0.0).is_some());
        assert!(Rule::Count(64).refuses(1.0).is_none());
        assert!(Rule::Count(64).refuses(64.0).is_none());
        assert!(Rule::Count(64).refuses(65.0).is_some());
        assert!(Rule::Count(64).refuses(0.0).is_some());
        assert!(Rule::Count(64).refuses(8.5).is_some());
        assert_eq!(
            Rule::Count(64).refuses(0.0).unwrap(),
            "must be a whole number from 1 to 64"
        );
    }

    #[test]
    fn every_kind_reads_back_from_its_word_and_its_keys_are_distinct() {
        for kind in Kind::ALL {
            assert_eq!(Kind::from_word(kind.word()), Some(kind));
            let keys = kind.keys();
            let mut sorted = keys.clone();
            sorted.sort_unstable();
            sorted.dedup();
            assert_eq!(sorted.len(), keys.len(), "{kind:?}: {keys:?}");
            for s in kind.shorthands() {
                assert!(s.sets.iter().all(|f| kind.field_index(f).is_some()));
            }
        }
        assert_eq!(Kind::from_word("sprung"), None);
        assert_eq!(
            Kind::Spring.keys(),
            ["kind", "name", "between", "k", "kxx", "kyy", "kxy", "kyx"]
        );
    }
}
