//! Grouping the responses of one parameter point, reached from different starts, into
//! attractors (docs/model.md §11), in the spirit of Attractors.jl's featurize-and-group: each
//! response becomes a feature vector, and responses whose features agree within the
//! finite-window scatter of their kind are one attractor.
//!
//! The features of a response over its sampled revolutions: its kind — failed, chaotic
//! (λ > 0.02/rev), marginal (|λ| ≤ 0.02/rev, the band where the finite-window λ of a
//! periodic orbit and of a chaotic attractor overlap: docs/model.md §6.2, §11), regular,
//! or unresolved (no short period and no λ computed: a torus or chaos, which the Poincaré
//! points alone do not tell apart — never called chaotic without the evidence) — its disk
//! peak-to-peak in x and y, and the mean and spread of its once-per-revolution points in x,
//! y, vx, vy. Failed responses are one attractor; regular ones never join chaotic ones; a
//! marginal one may join either; an unresolved one joins only unresolved ones. Two responses are the same attractor when
//!
//! * both regular, or one regular and one marginal: every feature within [`REGULAR_TOLERANCE`] of the
//!   response scale (the larger p2p; the velocity scale is that times ω). A stable orbit or
//!   torus reached from two starts is the same set: its statistics agree to the rounding and
//!   truncation level (`verify`'s pointwise tolerances, ≤ 1e-3), and a torus's points at
//!   different places along it have the same mean and spread over a window of many
//!   revolutions, so one torus is not split; two distinct orbits (contact against no
//!   contact, forward against backward whirl, P1 against P2) differ in amplitude, mean or
//!   velocity statistics by far more than 2 %.
//! * otherwise (chaotic, marginal, or both unresolved): p2p within [`CHAOTIC_P2P`] and the statistics
//!   within [`CHAOTIC_STATS`] of the scale — the invariant tolerances of `verify`, because
//!   a chaotic attractor's window statistics scatter.
//!
//! A regular response (λ < −0.02/rev) that is still drifting — the mean or spread of its
//! once-per-revolution points over the first half of the window differs from the second
//! half's by more than [`REGULAR_TOLERANCE`] of the scale — has not settled onto its
//! attractor (a slow transient): it is of kind `Unsettled`, which joins only other
//! unsettled responses, and is not counted as an attractor: the transient was too short.
//! (A marginal response is not tested: its halves may scatter as a chaotic one's do.)
//!
//! Attractors are founded only by **steady** responses, whose window holds one regime (with
//! λ: no chaos spell ending inside it, analysis::escape's [`WindowRegime`]); each joins the
//! first attractor whose founder it matches (visited in grid order).
//! A **late escape** — a start that left chaos inside its window — is no attractor of its
//! own: it joins the first regular (or marginal) attractor whose founder's section
//! statistics the part of its window after the escape has, that part not chaotic (its p2p
//! is the whole window's, approach included), or else the unsettled responses; so does a
//! regular response with chaos after its decision point (intermittent: it joins a regular
//! or marginal attractor its window matches, founds none).
//! Attractors are then numbered by basin size, the largest 0.

use super::classify::{Class, LAMBDA_CHAOS};
use super::escape::WindowRegime;
use super::lyapunov::exponent;
use super::settle::moments_agree;

/// Regular responses: every feature within this fraction of the response scale.
pub const REGULAR_TOLERANCE: f64 = 0.02;
/// Chaotic responses: p2p within this fraction…
pub const CHAOTIC_P2P: f64 = 0.10;
/// …and the Poincaré statistics within this fraction of the scale.
pub const CHAOTIC_STATS: f64 = 0.05;
/// Absolute floor of the scale [µm].
pub const SCALE_FLOOR_UM: f64 = 1e-3;

/// What kind of response a feature vector describes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Failed,
    Chaotic,
    Marginal,
    Regular,
    /// Still drifting at the end of the window (module docs): no attractor yet.
    Unsettled,
    /// No short period and no λ computed: quasi-periodic or chaotic, unknown which.
    Unresolved,
}

impl Kind {
    /// The kind of an attractors.csv row: its name, where a chaotic group its starts
    /// escaped from (`transient`, analysis::escape) is chaotic.
    pub fn parse(name: &str) -> Option<Kind> {
        use Kind::*;
        [Failed, Chaotic, Marginal, Regular, Unsettled, Unresolved]
            .into_iter()
            .find(|k| k.name() == name)
            .or((name == "transient").then_some(Chaotic))
    }

    pub fn name(self) -> &'static str {
        match self {
            Kind::Failed => "failed",
            Kind::Chaotic => "chaotic",
            Kind::Marginal => "marginal",
            Kind::Regular => "regular",
            Kind::Unsettled => "unsettled",
            Kind::Unresolved => "unresolved",
        }
    }
}

/// Mean and spread of each coordinate of `points`.
fn moments(points: &[[f64; 4]]) -> ([f64; 4], [f64; 4]) {
    let n = points.len().max(1) as f64;
    let mean: [f64; 4] = std::array::from_fn(|k| points.iter().map(|q| q[k]).sum::<f64>() / n);
    let spread = std::array::from_fn(|k| {
        (points.iter().map(|q| (q[k] - mean[k]).powi(2)).sum::<f64>() / n).sqrt()
    });
    (mean, spread)
}

/// The features of one response.
#[derive(Clone, Debug, PartialEq)]
pub struct Features {
    pub kind: Kind,
    pub p2p: [f64; 2],
    /// Mean and spread of the Poincaré x, y [µm] and vx, vy [mm/s].
    pub mean: [f64; 4],
    pub spread: [f64; 4],
    /// ω [rad/s], for the velocity scale.
    pub speed: f64,
}

impl Features {
    /// The features of a response: its class and λ (docs/model.md §6.2; NaN when not
    /// computed), p2p, and Poincaré points (x, y µm; vx, vy mm/s) of the completed sampled
    /// revolutions.
    pub fn new(class: Class, lambda: f64, p2p: [f64; 2], points: &[[f64; 4]], speed: f64) -> Self {
        let kind = match class {
            Class::Diverged => Kind::Failed,
            Class::Chaotic => Kind::Chaotic,
            Class::NonPeriodic => Kind::Unresolved,
            _ if lambda.abs() <= LAMBDA_CHAOS => Kind::Marginal,
            Class::Periodic(_) | Class::QuasiPeriodic => Kind::Regular,
        };
        let (mean, spread) = moments(points);
        let scale = p2p[0].max(p2p[1]).max(SCALE_FLOOR_UM);
        let vscale = scale * speed * 1e-3;
        let drifting = kind == Kind::Regular && points.len() >= 8 && {
            let (a, b) = points.split_at(points.len() / 2);
            !moments_agree(&moments(a), &moments(b), scale, vscale, REGULAR_TOLERANCE)
        };
        Features {
            kind: if drifting { Kind::Unsettled } else { kind },
            p2p,
            mean,
            spread,
            speed,
        }
    }

    /// Whether `self` and `other` are one attractor (see the module's rule).
    pub fn same(&self, other: &Features) -> bool {
        use Kind::*;
        let regular = match (self.kind, other.kind) {
            (Failed, Failed) | (Unsettled, Unsettled) => return true,
            (Failed, _) | (_, Failed) | (Unsettled, _) | (_, Unsettled) => return false,
            (Unresolved, Unresolved) => false,
            (Unresolved, _) | (_, Unresolved) => return false,
            (Regular, Chaotic) | (Chaotic, Regular) => return false,
            (Regular, Regular) | (Regular, Marginal) | (Marginal, Regular) => true,
            _ => false,
        };
        let scale = self.p2p[0]
            .max(self.p2p[1])
            .max(other.p2p[0])
            .max(other.p2p[1])
            .max(SCALE_FLOOR_UM);
        // Velocities of a 1X motion of the scale, in mm/s.
        let vscale = scale * self.speed.max(other.speed) * 1e-3;
        let (p2p_tol, stat_tol) = if regular {
            (REGULAR_TOLERANCE, REGULAR_TOLERANCE)
        } else {
            (CHAOTIC_P2P, CHAOTIC_STATS)
        };
        let p2p_ok = (0..2).all(|k| (self.p2p[k] - other.p2p[k]).abs() <= p2p_tol * scale);
        let stats_ok = (0..4).all(|k| {
            let s = if k < 2 { scale } else { vscale };
            (self.mean[k] - other.mean[k]).abs() <= stat_tol * s
                && (self.spread[k] - other.spread[k]).abs() <= stat_tol * s
        });
        p2p_ok && stats_ok
    }
}

impl Features {
    /// Whether it is a regular or marginal response: one a start that left chaos may have
    /// reached (a marginal one's finite-window λ lies in the band where a weakly attracting
    /// torus's does).
    fn not_chaotic(&self) -> bool {
        matches!(self.kind, Kind::Regular | Kind::Marginal)
    }

    /// Whether the section statistics of `self` (the part of a window after an escape)
    /// agree with those of `founder`, a steady regular response, within
    /// [`REGULAR_TOLERANCE`] of the founder's scale. The p2p is not compared: a late
    /// escape's p2p is its whole window's, approach included.
    fn same_section(&self, founder: &Features) -> bool {
        let scale = founder.p2p[0].max(founder.p2p[1]).max(SCALE_FLOOR_UM);
        let vscale = scale * self.speed.max(founder.speed) * 1e-3;
        moments_agree(
            &(self.mean, self.spread),
            &(founder.mean, founder.spread),
            scale,
            vscale,
            REGULAR_TOLERANCE,
        )
    }
}

/// How a response takes part in the grouping (analysis::escape's [`WindowRegime`]).
#[derive(Clone, Debug, PartialEq)]
pub enum Role {
    /// Its window is one regime (or, without λ, not known to be otherwise): it may found an
    /// attractor.
    Steady,
    /// It left chaos inside its window: the features of the part of its window after its
    /// decision point decide its basin.
    LateEscape(Features),
    /// A regular response with chaos after its decision point: it may join a regular
    /// attractor its window matches, but founds none.
    Intermittent,
}

/// A response as the grouping sees it: its features over its sampled window, and its role.
#[derive(Clone, Debug, PartialEq)]
pub struct Response {
    pub features: Features,
    pub role: Role,
}

impl Response {
    /// A response whose window is one regime (or whose regime is not known: without λ).
    pub fn steady(features: Features) -> Self {
        Response {
            features,
            role: Role::Steady,
        }
    }

    /// The response of a start whose window stands as `regime` says, with its physical
    /// section points and its twin's growths over the sampled window.
    pub fn new(
        features: Features,
        regime: WindowRegime,
        points: &[[f64; 4]],
        growth: &[f64],
    ) -> Self {
        let role = match regime {
            WindowRegime::Steady => Role::Steady,
            WindowRegime::ChaosLate if features.kind == Kind::Regular => Role::Intermittent,
            WindowRegime::ChaosLate => Role::Steady,
            WindowRegime::LateEscape { decided_from } => {
                let k = decided_from as usize;
                let part = points.get(k..).unwrap_or(&[]);
                let lambda = exponent(growth.get(k..).unwrap_or(&[]));
                let (mean, spread) = moments(part);
                let kind = if lambda < -LAMBDA_CHAOS {
                    Kind::Regular
                } else if lambda > LAMBDA_CHAOS {
                    Kind::Chaotic
                } else {
                    Kind::Marginal
                };
                Role::LateEscape(Features {
                    kind,
                    p2p: features.p2p,
                    mean,
                    spread,
                    speed: features.speed,
                })
            }
        };
        Response { features, role }
    }

    /// Whether it escaped inside its window.
    pub fn late_escape(&self) -> bool {
        matches!(self.role, Role::LateEscape(_))
    }

    /// Whether it belongs to the attractor founded by `founder` (a steady response): by the
    /// module's rule; a late escape when its part after the escape is not chaotic and has
    /// the section statistics of a regular or marginal founder; an intermittent one when
    /// the founder is regular or marginal and its window matches.
    pub fn joins(&self, founder: &Features) -> bool {
        match &self.role {
            Role::Steady => founder.same(&self.features),
            Role::LateEscape(part) => {
                founder.not_chaotic() && part.kind != Kind::Chaotic && part.same_section(founder)
            }
            Role::Intermittent => founder.not_chaotic() && founder.same(&self.features),
        }
    }

    /// The first of `founders` (in founding order) it joins.
    pub fn first_joined<'a>(
        &self,
        founders: impl IntoIterator<Item = &'a Features>,
    ) -> Option<usize> {
        founders.into_iter().position(|f| self.joins(f))
    }
}

/// The attractors of one parameter point's responses.
#[derive(Clone, Debug, PartialEq)]
pub struct Grouping {
    /// Each response's attractor (0 for the largest basin; ties by first appearance).
    pub id: Vec<usize>,
    /// The members of each attractor in that numbering, its founder first.
    pub members: Vec<Vec<usize>>,
    /// Each attractor's kind: its founder's, or `Unsettled` for the late escapes and
    /// intermittent responses that joined no regular attractor.
    pub kinds: Vec<Kind>,
}

/// Groups `responses` into attractors. Attractors are founded only by steady responses
/// (no change of regime inside their window), visited in grid order, each joining the
/// first attractor whose founder it matches; then each late escape (and intermittent
/// response) joins the first regular or marginal attractor it matches, or else the unsettled
/// responses — never an attractor of its own (which would bias the basin fractions low).
pub fn group(responses: &[Response]) -> Grouping {
    let mut members: Vec<Vec<usize>> = Vec::new();
    let mut kinds: Vec<Kind> = Vec::new();
    let (steady, joining): (Vec<usize>, Vec<usize>) =
        (0..responses.len()).partition(|&i| responses[i].role == Role::Steady);
    for i in steady {
        let founders = members.iter().map(|g| &responses[g[0]].features);
        match responses[i].first_joined(founders) {
            Some(k) => members[k].push(i),
            None => {
                members.push(vec![i]);
                kinds.push(responses[i].features.kind);
            }
        }
    }
    for i in joining {
        let founders = members.iter().map(|g| &responses[g[0]].features);
        let k = responses[i]
            .first_joined(founders)
            .or_else(|| kinds.iter().position(|&k| k == Kind::Unsettled));
        match k {
            Some(k) => members[k].push(i),
            None => {
                members.push(vec![i]);
                kinds.push(Kind::Unsettled);
            }
        }
    }
    // By basin size, largest first; ties keep the order of first appearance.
    let mut order: Vec<usize> = (0..members.len()).collect();
    order.sort_by(|&a, &b| {
        let (ga, gb) = (&members[a], &members[b]);
        gb.len().cmp(&ga.len()).then(ga[0].cmp(&gb[0]))
    });
    let members: Vec<Vec<usize>> = order.iter().map(|&k| members[k].clone()).collect();
    let kinds: Vec<Kind> = order.iter().map(|&k| kinds[k]).collect();
    let mut id = vec![0; responses.len()];
    for (k, g) in members.iter().enumerate() {
        for &i in g {
            id[i] = k;
        }
    }
    Grouping { id, members, kinds }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The grouping of responses that are all steady.
    fn grouped(features: &[Features]) -> (Vec<usize>, Vec<Vec<usize>>) {
        let responses: Vec<Response> = features.iter().cloned().map(Response::steady).collect();
        let g = group(&responses);
        (g.id, g.members)
    }

    #[test]
    fn a_kind_is_parsed_from_its_name_and_a_transient_group_is_chaotic() {
        use Kind::*;
        for kind in [Failed, Chaotic, Marginal, Regular, Unsettled, Unresolved] {
            assert_eq!(Kind::parse(kind.name()), Some(kind));
        }
        assert_eq!(Kind::parse("transient"), Some(Chaotic));
        assert_eq!(Kind::parse("torus"), None);
        assert_eq!(Kind::parse(""), None);
    }

    fn ring(n: usize, r: f64, phase: f64) -> Vec<[f64; 4]> {
        // Points on an irrationally rotating circle: a torus section.
        (0..n)
            .map(|k| {
                let a = phase + k as f64 * 2.399963;
                [r * a.cos(), r * a.sin(), -r * a.sin(), r * a.cos()]
            })
            .collect()
    }

    #[test]
    fn one_torus_is_kept_whole_and_two_orbits_split() {
        let speed = 1000.0;
        // One torus entered at four different places along it: one attractor.
        let torus: Vec<Features> = [0.0, 0.7, 2.1, 4.0]
            .iter()
            .map(|&phase| {
                let pts = ring(150, 5.0, phase);
                Features::new(Class::QuasiPeriodic, -0.5, [10.0, 10.0], &pts, speed)
            })
            .collect();
        let (id, groups) = grouped(&torus);
        assert_eq!(groups.len(), 1, "{id:?}");
        // Two P1 orbits: the no-contact one (8 µm) and a contact one (25 µm); and the same
        // amplitude whirling backwards (velocities mirrored).
        let p1 = |x: f64, y: f64, vx: f64, vy: f64, p2p: f64| {
            Features::new(
                Class::Periodic(1),
                -0.3,
                [p2p, p2p],
                &[[x, y, vx, vy]; 150],
                speed,
            )
        };
        let responses = vec![
            p1(3.0, -1.0, 2.0, 5.0, 8.0),
            p1(3.0, -1.0, 2.0, 5.0, 8.0),
            p1(12.0, 4.0, -9.0, 20.0, 25.0),
            p1(3.0, -1.0, -2.0, -5.0, 8.0),
            p1(3.0, -1.0, 2.0, 5.0, 8.0),
        ];
        let (id, groups) = grouped(&responses);
        assert_eq!(groups.len(), 3);
        assert_eq!(id, vec![0, 0, 1, 2, 0], "the largest basin is attractor 0");
        // Kinds never mix: a chaotic response and a failed one are their own attractors.
        let chaotic = Features::new(
            Class::Chaotic,
            0.08,
            [8.0, 8.0],
            &ring(150, 4.0, 0.0),
            speed,
        );
        let failed = Features::new(Class::Diverged, f64::NAN, [f64::NAN, f64::NAN], &[], speed);
        let (_, groups) = grouped(&[
            responses[0].clone(),
            chaotic.clone(),
            failed.clone(),
            failed,
        ]);
        assert_eq!(
            groups.iter().map(Vec::len).collect::<Vec<_>>(),
            vec![2, 1, 1]
        );
        // A chaotic attractor whose finite-window λ fell into the marginal band stays with
        // it; a regular orbit of the same size does not.
        let marginal = Features::new(
            Class::QuasiPeriodic,
            0.015,
            [8.3, 8.1],
            &ring(150, 4.1, 1.0),
            speed,
        );
        assert!(chaotic.same(&marginal));
        let regular = Features::new(
            Class::QuasiPeriodic,
            -0.3,
            [8.3, 8.1],
            &ring(150, 4.1, 1.0),
            speed,
        );
        assert!(!chaotic.same(&regular));
    }

    #[test]
    fn a_drifting_response_is_unsettled_and_no_attractor() {
        let speed = 1000.0;
        // A P1 orbit whose Poincaré point still creeps towards its fixed point, e^(−0.02 n):
        // after the first half of the window it has moved by more than 2 % of its p2p.
        let creeping = |d0: f64| -> Vec<[f64; 4]> {
            (0..150)
                .map(|n| [3.0 + d0 * (-0.02 * n as f64).exp(), -1.0, 2.0, 5.0])
                .collect()
        };
        let f = |pts: &[[f64; 4]]| Features::new(Class::Periodic(1), -0.03, [8.0, 8.0], pts, speed);
        let (slow, settled) = (f(&creeping(10.0)), f(&creeping(0.1)));
        assert_eq!(slow.kind, Kind::Unsettled);
        assert_eq!(
            settled.kind,
            Kind::Regular,
            "drift 0.1·(1 − e^−1.5) µm < 2 % of 8 µm"
        );
        let (id, groups) = grouped(&[slow.clone(), settled.clone(), f(&creeping(12.0))]);
        assert_eq!(groups.len(), 2);
        assert_eq!(id[0], id[2], "unsettled responses are kept together, apart");
        assert!(!slow.same(&settled));
        // A chaotic response's halves scatter: never unsettled.
        let chaotic = Features::new(Class::Chaotic, 0.1, [8.0, 8.0], &creeping(10.0), speed);
        assert_eq!(chaotic.kind, Kind::Chaotic);
    }

    #[test]
    fn the_tolerance_decides_at_its_edge() {
        let speed = 1000.0;
        let at = |p2p: f64| {
            Features::new(
                Class::Periodic(1),
                -0.3,
                [p2p, 10.0],
                &[[1.0, 1.0, 0.0, 0.0]; 10],
                speed,
            )
        };
        assert!(at(10.0).same(&at(10.19)));
        assert!(!at(10.0).same(&at(10.25)));
    }

    fn plain(kind: Kind, p2p: [f64; 2], speed: f64) -> Features {
        Features {
            kind,
            p2p,
            mean: [1.0, -2.0, 3.0, -4.0],
            spread: [0.5, 0.6, 0.7, 0.8],
            speed,
        }
    }

    #[test]
    fn every_feature_is_compared_at_its_own_tolerance_and_scale() {
        // p2p 10 µm at 2000 rad/s: the position scale is 10 µm, the velocity scale
        // 10 µm · 2000 rad/s = 20 mm/s. Regular: 2 % of each (0.2 µm, 0.4 mm/s).
        // Chaotic: p2p within 10 % (1 µm), statistics within 5 % (0.5 µm, 1 mm/s).
        for (kind, p2p_tol, pos_tol, vel_tol) in [
            (Kind::Regular, 0.2, 0.2, 0.4),
            (Kind::Chaotic, 1.0, 0.5, 1.0),
        ] {
            let a = plain(kind, [10.0, 4.0], 2000.0);
            assert!(a.same(&a.clone()));
            type Edit = Box<dyn Fn(&mut Features, f64)>;
            let mut edits: Vec<(&str, Edit, f64)> = vec![
                ("p2p y", Box::new(|f, d| f.p2p[1] += d), p2p_tol),
                ("p2p x down", Box::new(|f, d| f.p2p[0] -= d), p2p_tol),
            ];
            for k in 0..4 {
                let tol = if k < 2 { pos_tol } else { vel_tol };
                edits.push(("mean", Box::new(move |f, d| f.mean[k] += d), tol));
                edits.push(("spread", Box::new(move |f, d| f.spread[k] -= d), tol));
            }
            for (what, edit, tol) in &edits {
                let mut inside = a.clone();
                edit(&mut inside, 0.9 * tol);
                assert!(a.same(&inside), "{kind:?} {what} within {tol}");
                assert!(inside.same(&a), "{kind:?} {what}: symmetric");
                let mut outside = a.clone();
                edit(&mut outside, 1.1 * tol);
                assert!(!a.same(&outside), "{kind:?} {what} beyond {tol}");
                assert!(!outside.same(&a), "{kind:?} {what}: symmetric");
            }
        }
        // The velocity scale is at the larger speed of the two.
        let small = plain(Kind::Regular, [5.0, 10.0], 1000.0);
        let mut big = plain(Kind::Regular, [5.0, 10.0], 2000.0);
        big.mean[3] += 0.35;
        assert!(small.same(&big), "0.35 mm/s within 2 % of 20 mm/s");
        assert!(big.same(&small));
    }

    #[test]
    fn kinds_join_only_as_the_rule_says() {
        use Kind::*;
        let f = |k: Kind| plain(k, [10.0, 10.0], 1000.0);
        let joins = [
            (Failed, Failed, true),
            (Unsettled, Unsettled, true),
            (Failed, Regular, false),
            (Chaotic, Failed, false),
            (Unsettled, Regular, false),
            (Marginal, Unsettled, false),
            (Regular, Chaotic, false),
            (Chaotic, Regular, false),
            (Regular, Marginal, true),
            (Marginal, Regular, true),
            (Marginal, Chaotic, true),
            (Chaotic, Chaotic, true),
        ];
        for (a, b, same) in joins {
            assert_eq!(f(a).same(&f(b)), same, "{a:?} with {b:?}");
        }
        // Regular with marginal uses the regular tolerance; chaotic with marginal the
        // chaotic one: a 0.5 µm p2p difference (5 %) parts the first pair only.
        let mut m = f(Marginal);
        m.p2p[0] += 0.5;
        assert!(!f(Regular).same(&m));
        assert!(f(Chaotic).same(&m));
        // Failed and unsettled ignore the values: NaN features still join their kind.
        let mut nan = f(Failed);
        nan.p2p = [f64::NAN; 2];
        assert!(nan.same(&f(Failed)));
        // Unresolved joins unresolved only, within the chaotic tolerances (10 % p2p).
        let mut u = f(Unresolved);
        assert!(u.same(&f(Unresolved)));
        for other in [Failed, Chaotic, Marginal, Regular, Unsettled] {
            assert!(!u.same(&f(other)) && !f(other).same(&u), "{other:?}");
        }
        u.p2p[0] += 0.9;
        assert!(u.same(&f(Unresolved)));
        u.p2p[0] += 0.3;
        assert!(!u.same(&f(Unresolved)));
        let names: Vec<&str> = [Failed, Chaotic, Marginal, Regular, Unsettled, Unresolved]
            .map(Kind::name)
            .to_vec();
        assert_eq!(
            names,
            [
                "failed",
                "chaotic",
                "marginal",
                "regular",
                "unsettled",
                "unresolved"
            ]
        );
    }

    #[test]
    fn moments_are_the_mean_and_the_rms_spread() {
        let (mean, spread) = moments(&[[1.0, 2.0, 0.0, 5.0], [3.0, 2.0, 4.0, -5.0]]);
        assert_eq!(mean, [2.0, 2.0, 2.0, 0.0]);
        assert_eq!(spread, [1.0, 0.0, 2.0, 5.0]);
        assert_eq!(moments(&[]), ([0.0; 4], [0.0; 4]));
    }

    #[test]
    fn the_kind_follows_class_and_lambda() {
        let pts = [[1.0, 1.0, 0.0, 0.0]; 10];
        let kind = |c: Class, l: f64| Features::new(c, l, [1.0, 1.0], &pts, 1000.0).kind;
        assert_eq!(kind(Class::Diverged, f64::NAN), Kind::Failed);
        assert_eq!(kind(Class::Chaotic, 0.1), Kind::Chaotic);
        // Without λ, no short period is no evidence of chaos: unresolved, never chaotic —
        // nor regular.
        assert_eq!(kind(Class::NonPeriodic, f64::NAN), Kind::Unresolved);
        assert_eq!(kind(Class::Periodic(3), f64::NAN), Kind::Regular);
        assert_eq!(kind(Class::QuasiPeriodic, 0.02), Kind::Marginal);
        assert_eq!(kind(Class::QuasiPeriodic, -0.02), Kind::Marginal);
        assert_eq!(kind(Class::QuasiPeriodic, -0.021), Kind::Regular);
        assert_eq!(kind(Class::Periodic(2), -0.5), Kind::Regular);
        // A drift in y, or in a velocity, also makes it unsettled (the velocity at ω's scale).
        let drift = |k: usize, by: f64| -> Vec<[f64; 4]> {
            (0..20)
                .map(|n| {
                    let mut q = [1.0, 1.0, 0.0, 0.0];
                    if n >= 10 {
                        q[k] += by;
                    }
                    q
                })
                .collect()
        };
        let f = |pts: &[[f64; 4]]| Features::new(Class::Periodic(1), -0.3, [1.0, 1.0], pts, 1000.0);
        // Scale 1 µm; velocity scale 1 mm/s: 2 % is 0.02 in either.
        assert_eq!(f(&drift(1, 0.03)).kind, Kind::Unsettled);
        assert_eq!(f(&drift(1, 0.01)).kind, Kind::Regular);
        assert_eq!(f(&drift(3, 0.03)).kind, Kind::Unsettled);
        assert_eq!(f(&drift(2, 0.01)).kind, Kind::Regular);
        // Fewer than 8 points: not tested for drift.
        assert_eq!(f(&drift(1, 0.5)[6..13]).kind, Kind::Regular);
    }
    /// A torus (ring of radius 5 µm, p2p 10 µm) at 1000 rad/s, entered at `phase`.
    fn torus_features(points: &[[f64; 4]], lambda: f64, p2p: f64) -> Features {
        Features::new(Class::QuasiPeriodic, lambda, [p2p, p2p], points, 1000.0)
    }

    /// 150 points: `approach` of them far off the torus (an approach from chaos), then the
    /// torus.
    fn approaching(approach: usize) -> Vec<[f64; 4]> {
        let mut pts = ring(150, 5.0, 0.3);
        for q in pts.iter_mut().take(approach) {
            q[0] += 3.0;
            q[2] -= 4.0;
        }
        pts
    }

    #[test]
    fn a_late_escape_joins_the_attractor_its_part_after_the_escape_matches() {
        let steady = Response::steady(torus_features(&ring(150, 5.0, 0.0), -0.07, 10.0));
        // Its window: 75 revolutions of approach (larger p2p, weaker λ over the window),
        // then the torus; its twin's growths e^(+0.09) then e^(−0.07).
        let pts = approaching(75);
        let growth: Vec<f64> = (0..150)
            .map(|k| {
                if k < 75 {
                    0.09f64.exp()
                } else {
                    (-0.07f64).exp()
                }
            })
            .collect();
        let whole = torus_features(&pts, exponent(&growth), 13.0);
        assert!(
            !steady.features.same(&whole),
            "its whole window is not the torus"
        );
        let late = Response::new(
            whole.clone(),
            WindowRegime::LateEscape { decided_from: 75 },
            &pts,
            &growth,
        );
        assert!(late.late_escape());
        assert!(late.joins(&steady.features));
        // Listed first, it still does not found an attractor: the steady one does.
        let g = group(&[late.clone(), steady.clone()]);
        assert_eq!(g.members, vec![vec![1, 0]]);
        assert_eq!(g.kinds, vec![Kind::Regular]);
        // Its part judged from where the approach still shows (from 50): no match, so it
        // is unsettled — neither an attractor of its own nor the torus.
        let early = Response::new(
            whole.clone(),
            WindowRegime::LateEscape { decided_from: 50 },
            &pts,
            &growth,
        );
        assert!(!early.joins(&steady.features));
        let g = group(&[steady.clone(), early.clone(), early.clone()]);
        assert_eq!(g.members, vec![vec![1, 2], vec![0]]);
        assert_eq!(g.kinds, vec![Kind::Unsettled, Kind::Regular]);
        assert_eq!(g.id, vec![1, 0, 0]);
        // A part that is not regular (still chaotic after the decision point by its λ)
        // joins no regular attractor.
        let chaotic_part: Vec<f64> = vec![0.09f64.exp(); 150];
        let still = Response::new(
            whole.clone(),
            WindowRegime::LateEscape { decided_from: 75 },
            &pts,
            &chaotic_part,
        );
        assert!(!still.joins(&steady.features));
        // Nor does it join a chaotic attractor of the same statistics; a marginal one (a
        // weakly attracting torus's finite-window λ) it does.
        let chaos = Features {
            kind: Kind::Chaotic,
            ..steady.features.clone()
        };
        assert!(!late.joins(&chaos));
        let marginal = Features {
            kind: Kind::Marginal,
            ..steady.features.clone()
        };
        assert!(late.joins(&marginal));
        // A part in the marginal band (λ −0.01/rev after the escape) joins too.
        let weak: Vec<f64> = (0..150)
            .map(|k| {
                if k < 75 {
                    0.09f64.exp()
                } else {
                    (-0.01f64).exp()
                }
            })
            .collect();
        let weakly = Response::new(
            whole.clone(),
            WindowRegime::LateEscape { decided_from: 75 },
            &pts,
            &weak,
        );
        assert!(weakly.joins(&steady.features) && weakly.joins(&marginal));
        // Alone, a late escape is unsettled.
        let g = group(&[late]);
        assert_eq!(
            (g.members.clone(), g.kinds),
            (vec![vec![0]], vec![Kind::Unsettled])
        );
    }

    #[test]
    fn an_intermittent_response_joins_a_regular_attractor_and_founds_none() {
        let torus = ring(150, 5.0, 0.0);
        let steady = Response::steady(torus_features(&torus, -0.07, 10.0));
        let intermittent = Response::new(
            torus_features(&ring(150, 5.0, 1.0), -0.06, 10.05),
            WindowRegime::ChaosLate,
            &torus,
            &[],
        );
        assert_eq!(intermittent.role, Role::Intermittent);
        assert!(!intermittent.late_escape());
        assert!(intermittent.joins(&steady.features));
        // One of another size does not join the torus for being regular.
        let far = Response::new(
            torus_features(&ring(150, 9.0, 1.0), -0.06, 18.0),
            WindowRegime::ChaosLate,
            &torus,
            &[],
        );
        assert!(!far.joins(&steady.features));
        let g = group(&[intermittent.clone(), steady.clone()]);
        assert_eq!(
            (g.members, g.kinds),
            (vec![vec![1, 0]], vec![Kind::Regular])
        );
        let g = group(std::slice::from_ref(&intermittent));
        assert_eq!(g.kinds, vec![Kind::Unsettled]);
        // A chaotic or marginal response with chaos late in its window is still in the
        // chaotic set: steady.
        let chaotic = Features::new(Class::Chaotic, 0.08, [10.0; 2], &torus, 1000.0);
        let r = Response::new(chaotic, WindowRegime::ChaosLate, &torus, &[]);
        assert_eq!(r.role, Role::Steady);
        // Nor does an intermittent response join a chaotic attractor it resembles; a
        // marginal one it does.
        let chaos = Features {
            kind: Kind::Chaotic,
            ..steady.features.clone()
        };
        assert!(!intermittent.joins(&chaos));
        let marginal = Features {
            kind: Kind::Marginal,
            ..steady.features.clone()
        };
        assert!(intermittent.joins(&marginal));
    }

    #[test]
    fn attractors_are_numbered_by_basin_and_unsettled_ones_kept_together() {
        let a = Response::steady(torus_features(&ring(150, 5.0, 0.0), -0.07, 10.0));
        let b = Response::steady(Features::new(
            Class::Periodic(1),
            -0.3,
            [25.0, 25.0],
            &[[12.0, 4.0, -9.0, 20.0]; 150],
            1000.0,
        ));
        let drifting = Response::steady(Features {
            kind: Kind::Unsettled,
            ..b.features.clone()
        });
        let lost = Response::new(
            a.features.clone(),
            WindowRegime::LateEscape { decided_from: 140 },
            &approaching(145),
            &[0.05f64.exp(); 150],
        );
        // The unsettled steady response founds the unsettled group; the late escape that
        // matches nothing joins it.
        let g = group(&[b.clone(), drifting, lost, a.clone(), b.clone()]);
        assert_eq!(g.members, vec![vec![0, 4], vec![1, 2], vec![3]]);
        assert_eq!(g.kinds, vec![Kind::Regular, Kind::Unsettled, Kind::Regular]);
        assert_eq!(g.id, vec![0, 1, 1, 2, 0]);
    }

    #[test]
    fn a_part_after_the_escape_is_compared_at_the_founders_scales() {
        // Founder: p2p 10 µm at 2000 rad/s, so 2 % is 0.2 µm for positions and
        // 0.2 µm × 2000 rad/s = 0.4 mm/s for velocities; the part's own p2p (30 µm, its
        // approach) neither widens nor narrows them.
        let founder = plain(Kind::Regular, [10.0, 4.0], 2000.0);
        for k in 0..4 {
            let tol = if k < 2 { 0.2 } else { 0.4 };
            for (edit, name) in [(0usize, "mean"), (1, "spread")] {
                let mut part = plain(Kind::Regular, [30.0, 30.0], 1000.0);
                let field = |f: &mut Features, d: f64| {
                    if edit == 0 {
                        f.mean[k] += d
                    } else {
                        f.spread[k] -= d
                    }
                };
                field(&mut part, 0.9 * tol);
                assert!(part.same_section(&founder), "{name} {k} within {tol}");
                field(&mut part, 0.2 * tol);
                assert!(!part.same_section(&founder), "{name} {k} beyond {tol}");
            }
        }
        // The velocity scale is at the larger speed of the two: founder at 1000 rad/s
        // (0.2 mm/s), part at 2000 (0.4 mm/s).
        let slow = plain(Kind::Regular, [10.0, 4.0], 1000.0);
        let mut fast = plain(Kind::Regular, [30.0, 30.0], 2000.0);
        fast.mean[2] += 0.3;
        assert!(fast.same_section(&slow), "0.3 mm/s within 2 % of 20 mm/s");
        fast.mean[2] += 0.15;
        assert!(!fast.same_section(&slow));
        // A founder below the scale floor is compared at 1e-3 µm.
        let tiny = plain(Kind::Regular, [0.0, 0.0], 1000.0);
        let mut near = tiny.clone();
        near.mean[0] += 1.5e-5;
        assert!(near.same_section(&tiny));
        near.mean[0] += 1e-5;
        assert!(!near.same_section(&tiny));
    }
}
