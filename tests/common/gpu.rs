//! One GPU policy for every test: `ROTORSWEEP_REQUIRE_GPU` names the GPU APIs the tests must
//! cover (comma list: `vulkan,gl`, as scripts/test.sh sets it) and, with `+f64` after an API
//! (`vulkan+f64`), the f64 kernel there too. A required API or precision that cannot run
//! fails the test; with the variable unset the tests try Vulkan and GL, run where an
//! adapter opens and say on stderr what they skipped. Nothing required is skipped silently.

use rotorsweep::gpu::GpuBackend;
use rotorsweep::gpu::context::{GpuContext, parse_backends};
use rotorsweep::vocab::Precision;

/// What the environment requires of the GPU tests.
#[derive(Clone, Debug, Default)]
pub struct GpuPolicy {
    /// (API, f64 required too).
    pub required: Vec<(String, bool)>,
}

impl GpuPolicy {
    pub fn from_env() -> Self {
        GpuPolicy::parse(&std::env::var("ROTORSWEEP_REQUIRE_GPU").unwrap_or_default())
    }

    pub fn parse(text: &str) -> Self {
        let required = text
            .split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .map(|s| match s.split_once('+') {
                Some((api, "f64")) => (api.to_string(), true),
                Some((_, other)) => panic!("ROTORSWEEP_REQUIRE_GPU: unknown requirement +{other}"),
                None => (s.to_string(), false),
            })
            .collect();
        GpuPolicy { required }
    }

    /// The APIs to try: the required ones, or Vulkan and GL.
    pub fn apis(&self) -> Vec<String> {
        if self.required.is_empty() {
            vec!["vulkan".into(), "gl".into()]
        } else {
            self.required.iter().map(|(a, _)| a.clone()).collect()
        }
    }

    /// Whether `api` must run in `precision`.
    pub fn must_run(&self, api: &str, precision: Precision) -> bool {
        self.required
            .iter()
            .any(|(a, f64)| a == api && (precision == Precision::F32 || *f64))
    }

    /// `api` could not run in `precision` (`why`): a failure when the environment requires
    /// it, otherwise said on stderr.
    pub fn cannot_run(&self, api: &str, precision: Precision, why: &str) {
        assert!(
            !self.must_run(api, precision),
            "required GPU API {api} ({}) cannot run: {why}",
            precision.name()
        );
        eprintln!("GPU test skipped on {api} in {}: {why}", precision.name());
    }
}

/// A GPU backend per API the policy tries, in `precision` (those that cannot open are
/// skipped, or fail the test when required).
pub fn gpu_backends(precision: Precision) -> Vec<GpuBackend> {
    let policy = GpuPolicy::from_env();
    let mut out = Vec::new();
    for api in policy.apis() {
        let backends = parse_backends(Some(&api)).expect("a known API");
        match GpuContext::open(backends, None, precision) {
            Ok(ctx) => {
                eprintln!(
                    "GPU test on {} ({}, {})",
                    ctx.adapter.name, ctx.adapter.backend, ctx.adapter.driver
                );
                out.push(GpuBackend::new(ctx, precision).expect("kernels compile"));
            }
            Err(e) => policy.cannot_run(&api, precision, &format!("{e:#}")),
        }
    }
    out
}

/// The device of every required API (or, with the variable unset, of those that have an
/// adapter) in `precision`, for tests that run their own shaders.
pub fn gpu_contexts(precision: Precision) -> Vec<GpuContext> {
    let policy = GpuPolicy::from_env();
    let mut out = Vec::new();
    for api in policy.apis() {
        let backends = parse_backends(Some(&api)).expect("a known API");
        match GpuContext::open(backends, None, precision) {
            Ok(ctx) => out.push(ctx),
            Err(e) => policy.cannot_run(&api, precision, &format!("{e:#}")),
        }
    }
    out
}

/// The `--gpu-backend` values command-line tests run sweeps on: the required APIs, or (with
/// the variable unset) those of Vulkan and GL that have an adapter.
pub fn gpu_cli_apis() -> Vec<String> {
    let policy = GpuPolicy::from_env();
    policy
        .apis()
        .into_iter()
        .filter(|api| {
            let opens = parse_backends(Some(api))
                .ok()
                .is_some_and(|b| GpuContext::open(b, None, Precision::F32).is_ok());
            if !opens {
                policy.cannot_run(api, Precision::F32, "no adapter");
            }
            opens
        })
        .collect()
}

#[test]
fn the_policy_reads_apis_and_f64() {
    let p = GpuPolicy::parse("vulkan+f64, gl");
    assert_eq!(p.apis(), ["vulkan", "gl"]);
    assert!(p.must_run("vulkan", Precision::F64) && p.must_run("gl", Precision::F32));
    assert!(!p.must_run("gl", Precision::F64) && !p.must_run("metal", Precision::F32));
    let unset = GpuPolicy::parse("");
    assert_eq!(unset.apis(), ["vulkan", "gl"]);
    assert!(!unset.must_run("vulkan", Precision::F32));
    let r = std::panic::catch_unwind(|| p.cannot_run("vulkan", Precision::F64, "test"));
    assert!(r.is_err(), "a required precision that cannot run fails");
    unset.cannot_run("gl", Precision::F64, "test"); // only said
}
