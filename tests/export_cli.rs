//! End to end: `uav export` of trained policies, the C export built with the host compiler
//! and with `arm-none-eabi-gcc` for a Cortex-M4F run under `qemu-system-arm -M
//! netduinoplus2` (an STM32F405), and the Rust export built as `no_std`.
//!
//! A missing tool (`cc`, `arm-none-eabi-gcc`, `qemu-system-arm`, `rustc`) skips the check
//! that needs it with a message, unless `UAV_REQUIRE_EMBEDDED=1`, when it fails the test.
//!
//! Tolerance against the host runtime: the tests pin the portable kernels where they can
//! (before any kernel has run in this process), so `Policy::act` rounds each multiply and
//! add as the export does and sums in the same order (checked bit for bit by
//! `uav_rl::export::check`); the one remaining difference is `tanh`, the host's from glibc,
//! the export's libm-free (within 1.56 ulp). Where the network has no tanh (DQN) the actions
//! must be identical; where tanh is the last operation (TD3's output, SAC's squashing) they
//! may differ by a few ulp of 1 before scaling, so the bound is 8 ulp of 1 (`2^-20`) times
//! the action's half-range. The same bound holds against the portable kernels' arithmetic
//! computed through `check::host_act`, whatever kernels this process runs. Where another
//! test ran a kernel first and fused multiply-adds are in use, `Policy::act` rounds each
//! multiply-add once and the bound against it is `1e-5` of the half-range (sums of a few
//! hundred products below 10 in magnitude, rounded differently), with DQN's index allowed
//! to differ on at most 1 % of the observations (near ties).

use crate::common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::OnceLock;

use common::{fails_with, ok, scratch};
use uav_rl::export::{ExportNet, check, check::same_bits};
use uav_rl::nn::kernels::Isa;
use uav_rl::policy::Policy;

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Every test starts here, so that the portable kernels are pinned unless another test of
/// this process ran a kernel first (see the module's documentation); whether they are.
fn pin_portable() -> bool {
    Isa::Portable.pin().is_ok()
}

/// The tiny runs, trained once per test binary: (name, run directory).
fn runs() -> &'static [(&'static str, PathBuf)] {
    static RUNS: OnceLock<Vec<(&'static str, PathBuf)>> = OnceLock::new();
    RUNS.get_or_init(|| {
        let base = scratch("export_cli", "runs");
        let tiny = ["--set", "train.eval_every=0", "--set", "train.eval_episodes=1", "--quiet"];
        let specs: [(&str, Vec<&str>); 5] = [
            (
                "pendulum-td3",
                vec![
                    "pendulum",
                    "--algo",
                    "td3",
                    "--preset",
                    "thesis",
                    "--steps",
                    "600",
                    "--set",
                    "train.learning_starts=200",
                ],
            ),
            (
                "pendulum-sac",
                vec![
                    "pendulum",
                    "--algo",
                    "sac",
                    "--preset",
                    "thesis",
                    "--steps",
                    "600",
                    "--set",
                    "train.learning_starts=200",
                ],
            ),
            (
                "path-following-dqn",
                vec!["path-following", "--algo", "dqn", "--episodes", "2", "--set", "train.learning_starts=300"],
            ),
            (
                "landing",
                vec![
                    "landing",
                    "--algo",
                    "td3",
                    "--tilt",
                    "bc+td3",
                    "--set",
                    "train.total_steps=300",
                    "--set",
                    "tilt.demo_episodes=3",
                    "--set",
                    "tilt.bc.epochs=5",
                    "--set",
                    "tilt.warmup_episodes=1",
                    "--set",
                    "tilt.warmup_updates=20",
                ],
            ),
            (
                "ftc",
                vec![
                    "ftc",
                    "--algo",
                    "sac",
                    "--episodes",
                    "2",
                    "--set",
                    "ftc.episode_steps=300",
                    "--set",
                    "ftc.faults.healthy_episodes=1",
                    "--set",
                    "train.learning_starts=100",
                ],
            ),
        ];
        specs
            .into_iter()
            .map(|(name, args)| {
                let dir = base.join(name);
                let mut all = vec!["train"];
                all.extend(args);
                all.extend_from_slice(&tiny);
                all.extend(["--seed", "2", "--out", s(&dir)]);
                ok(&all);
                (name, dir)
            })
            .collect()
    })
}

/// The single-policy runs: an ftc directory's two agents are separate runs here.
fn policy_dirs() -> Vec<(String, PathBuf)> {
    let mut out = Vec::new();
    for (name, dir) in runs() {
        if *name == "ftc" {
            out.push(("ftc-lon".into(), dir.join("lon")));
            out.push(("ftc-lat".into(), dir.join("lat")));
        } else {
            out.push((name.to_string(), dir.clone()));
        }
    }
    out
}

/// Whether `tool` runs; if not, fails under `UAV_REQUIRE_EMBEDDED=1` and says so otherwise.
fn have(tool: &str, why: &str) -> bool {
    let found = Command::new(tool).arg("--version").stdout(Stdio::null()).stderr(Stdio::null()).status().is_ok();
    if !found {
        let msg = format!(
            "`{tool}` not found: {why} is skipped (Debian: apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm)"
        );
        assert!(
            std::env::var("UAV_REQUIRE_EMBEDDED").as_deref() != Ok("1"),
            "{msg}; UAV_REQUIRE_EMBEDDED=1 requires it"
        );
        eprintln!("{msg}");
    }
    found
}

fn run(cmd: &mut Command) -> String {
    let out = cmd.output().unwrap_or_else(|e| panic!("{cmd:?}: {e}"));
    assert!(
        out.status.success(),
        "{cmd:?} failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The harness sources, with the policy's prefix for `uav_policy`.
fn harness(dir: &Path, name: &str) -> (PathBuf, PathBuf, PathBuf, PathBuf) {
    let here = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/embedded");
    let copy = |f: &str| {
        let text = std::fs::read_to_string(here.join(f))
            .unwrap()
            .replace("uav_policy", name)
            .replace("UAV_POLICY", &name.to_ascii_uppercase());
        let p = dir.join(f);
        std::fs::write(&p, text).unwrap();
        p
    };
    (copy("vectors_main.c"), copy("cost_main.c"), copy("startup.c"), copy("stm32f405.ld"))
}

/// `i a0 a1 ...` lines (action bits in hex) into `[n, action_dim]` floats, and the self-test's count.
fn parse(stdout: &str, action_dim: usize) -> (Vec<f32>, i64) {
    let mut actions = Vec::new();
    let mut self_test = -1;
    for line in stdout.lines() {
        let mut it = line.split_whitespace();
        match it.next() {
            Some("self_test") => self_test = it.next().unwrap().parse().unwrap(),
            Some(_) => {
                let row: Vec<f32> = it.map(|h| f32::from_bits(u32::from_str_radix(h, 16).unwrap())).collect();
                assert_eq!(row.len(), action_dim, "{line}");
                actions.extend(row);
            }
            None => {}
        }
    }
    (actions, self_test)
}

/// Exports `dir` as C into a fresh folder; returns it with the loaded policy and its export.
fn export_c(group: &str, label: &str, dir: &Path) -> (PathBuf, Policy, ExportNet) {
    let out = scratch(group, label);
    let stdout = ok(&["export", s(dir), "--format", "c", "--out", s(&out)]);
    assert!(stdout.contains("uav_policy.c") && stdout.contains("parameters"), "{stdout}");
    for f in ["uav_policy.h", "uav_policy.c", "uav_policy_test.c"] {
        assert!(out.join(f).is_file(), "{label}: {f} missing");
    }
    let policy = Policy::load(dir).unwrap();
    let net = ExportNet::from_policy(&policy, dir).unwrap();
    (out, policy, net)
}

/// The test observations as the export wrote them, read back through the library.
fn observations(net: &ExportNet, policy: &mut Policy) -> Vec<f32> {
    uav_rl::export::TestVectors::generate(net, policy, uav_rl::export::TEST_VECTORS).observations
}

#[test]
fn host_c_build_matches_the_rust_runtime_on_1000_observations() {
    let pinned = pin_portable();
    if !have("cc", "the host C build") {
        return;
    }
    for (label, dir) in policy_dirs() {
        let (out, mut policy, net) = export_c("export_c_host", &label, &dir);
        let (main, ..) = harness(&out, "uav_policy");
        let exe = out.join("host");
        run(Command::new("cc")
            .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2", "-I"])
            .arg(&out)
            .args([out.join("uav_policy.c"), out.join("uav_policy_test.c"), main])
            .arg("-o")
            .arg(&exe));
        let (actions, self_test) = parse(&run(&mut Command::new(&exe)), net.action_dim());
        assert_eq!(self_test, 0, "{label}: the C self-test found mismatches");
        let obs = observations(&net, &mut policy);
        assert_eq!(actions.len(), 1000 * net.action_dim(), "{label}");
        let n = net.action_dim();
        let mut host = vec![0.0; n];
        let mut portable = vec![0.0; n];
        let mut reference = vec![0.0; n];
        let (mut worst, mut identical, mut index_differs) = (0.0f32, 0usize, 0usize);
        let argmax = policy.meta.head == uav_rl::policy::PolicyHead::Argmax;
        for (i, (o, c)) in obs.chunks_exact(net.obs_dim()).zip(actions.chunks_exact(n)).enumerate() {
            // Bit for bit: the C code is the exported pass.
            net.act_physical(o, &mut reference).unwrap();
            for j in 0..n {
                assert!(
                    same_bits(c[j], reference[j]),
                    "{label} obs {i}: C {} vs the exported pass {}",
                    c[j],
                    reference[j]
                );
            }
            // Within the tolerance: the host runtime, and the portable kernels' arithmetic.
            policy.act_physical(o, &mut host);
            check::host_act(&net, Isa::Portable, o, &mut portable).unwrap();
            for j in 0..n {
                let (lo, hi) = (policy.meta.action_low[j], policy.meta.action_high[j]);
                let half = 0.5 * (hi - lo);
                let p = if argmax { portable[j] } else { lo + (portable[j] + 1.0) * half };
                let tight = if argmax { 0.0 } else { 2f32.powi(-20) * half };
                assert!((c[j] - p).abs() <= tight, "{label} obs {i} action {j}: C {} vs portable kernels {p}", c[j]);
                let d = (c[j] - host[j]).abs();
                if pinned {
                    assert!(
                        d <= tight,
                        "{label} obs {i} action {j}: C {} vs Policy::act {} (tolerance {tight:e})",
                        c[j],
                        host[j]
                    );
                } else if argmax {
                    index_differs += usize::from(d != 0.0);
                } else {
                    assert!(
                        d <= 1e-5 * half,
                        "{label} obs {i} action {j}: C {} vs Policy::act {} (FMA kernels)",
                        c[j],
                        host[j]
                    );
                }
                worst = worst.max(d / half.max(1.0));
                identical += usize::from(same_bits(c[j], host[j]));
            }
        }
        assert!(index_differs <= 10, "{label}: {index_differs} of 1000 indices differ from Policy::act");
        eprintln!("{label}: {identical} of {} actions bit-identical to Policy::act, worst {worst:e}", 1000 * n);
        if pinned {
            assert!(identical > 900 * n, "{label}: tanh differs more often than a last-bit difference would");
        }
    }
}

#[test]
fn cortex_m4_build_under_qemu_reproduces_the_test_vectors() {
    pin_portable();
    if !have("arm-none-eabi-gcc", "the Cortex-M4F build") || !have("qemu-system-arm", "the run under QEMU") {
        return;
    }
    for (label, dir) in policy_dirs() {
        let (out, mut policy, net) = export_c("export_c_m4", &label, &dir);
        let (main, _, startup, script) = harness(&out, "uav_policy");
        let elf = out.join("policy.elf");
        run(Command::new("arm-none-eabi-gcc")
            .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2"])
            .args(["-mcpu=cortex-m4", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard", "-mthumb"])
            .args(["-DUAV_SEMIHOSTING", "--specs=rdimon.specs", "-nostartfiles", "-T"])
            .arg(&script)
            .arg("-I")
            .arg(&out)
            .args([startup, out.join("uav_policy.c"), out.join("uav_policy_test.c"), main])
            .args(["-lm", "-o"])
            .arg(&elf));
        let stdout = run(Command::new("qemu-system-arm")
            .args([
                "-M",
                "netduinoplus2",
                "-nographic",
                "-monitor",
                "none",
                "-semihosting-config",
                "enable=on,target=native",
                "-kernel",
            ])
            .arg(&elf)
            .stdin(Stdio::null()));
        let (actions, self_test) = parse(&stdout, net.action_dim());
        assert_eq!(self_test, 0, "{label}: the self-test on the Cortex-M4F found mismatches");
        let obs = observations(&net, &mut policy);
        assert_eq!(actions.len(), 1000 * net.action_dim(), "{label}: {stdout}");
        let mut want = vec![0.0; net.action_dim()];
        for (i, (o, got)) in obs.chunks_exact(net.obs_dim()).zip(actions.chunks_exact(net.action_dim())).enumerate() {
            net.act_physical(o, &mut want).unwrap();
            for (g, w) in got.iter().zip(&want) {
                assert!(same_bits(*g, *w), "{label} obs {i}: Cortex-M4F {g} vs the test vector {w}");
            }
        }
    }
}

#[test]
fn rust_export_builds_without_std_or_alloc_and_reproduces_the_vectors() {
    pin_portable();
    if !have("rustc", "the no_std build of the Rust export") {
        return;
    }
    for (label, dir) in policy_dirs() {
        let out = scratch("export_rust", &label);
        ok(&["export", s(&dir), "--format", "rust", "--out", s(&out)]);
        let module = std::fs::read_to_string(out.join("uav_policy.rs")).unwrap();
        assert!(
            !module.contains("std::") && !module.contains("alloc::") && !module.contains("extern crate"),
            "{label}"
        );
        // A no_std library: neither std nor alloc is linked, so any use of either fails to build.
        std::fs::write(
            out.join("lib.rs"),
            "#![no_std]\n#![deny(warnings)]\npub mod uav_policy;\npub mod uav_policy_test;\n\
             pub fn act(o: &[f32; uav_policy::OBS_DIM], a: &mut [f32; uav_policy::ACTION_DIM]) { uav_policy::act(o, a) }\n",
        )
        .unwrap();
        run(Command::new("rustc")
            .args([
                "--edition",
                "2021",
                "--crate-type",
                "rlib",
                "--crate-name",
                "policy",
                "-C",
                "panic=abort",
                "-O",
                "--out-dir",
            ])
            .arg(&out)
            .arg(out.join("lib.rs")));
        // The same module driven from a host program: the vectors, bit for bit.
        std::fs::write(
            out.join("main.rs"),
            "mod uav_policy;\nmod uav_policy_test;\nfn main() {\n    let mut bad = 0;\n    \
             for (o, want) in uav_policy_test::OBSERVATIONS.iter().zip(&uav_policy_test::ACTIONS) {\n        \
             let mut a = [0.0f32; uav_policy::ACTION_DIM];\n        uav_policy::act(o, &mut a);\n        \
             if a.iter().zip(want).any(|(x, y)| x != y) { bad += 1; }\n    }\n    \
             println!(\"{} {}\", uav_policy_test::OBSERVATIONS.len(), bad);\n}\n",
        )
        .unwrap();
        let exe = out.join("vectors");
        run(Command::new("rustc").args(["--edition", "2021", "-O", "-o"]).arg(&exe).arg(out.join("main.rs")));
        assert_eq!(run(&mut Command::new(&exe)).trim(), "1000 0", "{label}: the Rust export misses test vectors");
    }
}

#[test]
fn an_ftc_directory_exports_both_agents_and_they_link_together() {
    pin_portable();
    let (_, ftc) = runs().iter().find(|(n, _)| *n == "ftc").unwrap();
    let out = scratch("export_ftc", "both");
    let stdout = ok(&["export", s(ftc), "--format", "c", "--out", s(&out)]);
    for axis in ["lon", "lat"] {
        let f = out.join(axis).join(format!("uav_policy_{axis}.c"));
        assert!(f.is_file(), "{} missing: {stdout}", f.display());
        let h = std::fs::read_to_string(out.join(axis).join(format!("uav_policy_{axis}.h"))).unwrap();
        assert!(h.contains(&format!("void uav_policy_{axis}_act(")), "{h}");
    }
    // Each agent's observation width is its own (lon 8, lat 11 with the robust terms).
    assert!(
        stdout.contains("uav_policy_lon") && stdout.contains("(8 -> 1,") && stdout.contains("(11 -> 2,"),
        "{stdout}"
    );
    if !have("cc", "linking the two agents") {
        return;
    }
    let main = out.join("both.c");
    std::fs::write(
        &main,
        "#include \"uav_policy_lon.h\"\n#include \"uav_policy_lat.h\"\n\
         int main(void) { return uav_policy_lon_self_test() + uav_policy_lat_self_test(); }\n",
    )
    .unwrap();
    let exe = out.join("both");
    let mut cmd = Command::new("cc");
    cmd.args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2"]);
    for axis in ["lon", "lat"] {
        let d = out.join(axis);
        cmd.arg("-I")
            .arg(&d)
            .arg(d.join(format!("uav_policy_{axis}.c")))
            .arg(d.join(format!("uav_policy_{axis}_test.c")));
    }
    run(cmd.arg(&main).arg("-o").arg(&exe));
    let status = Command::new(&exe).status().unwrap();
    assert_eq!(status.code(), Some(0), "self-tests of both agents");
}

#[test]
fn onnx_export_is_a_protobuf_model_holding_the_weights() {
    pin_portable();
    let (_, dir) = &runs()[0];
    let out = scratch("export_formats", "onnx");
    ok(&["export", s(dir), "--format", "onnx", "--out", s(&out)]);
    let bytes = std::fs::read(out.join("uav_policy.onnx")).unwrap();
    // ModelProto: field 1 (ir_version, varint) = 8 first, and the weights inside as raw floats.
    assert_eq!(&bytes[..2], &[0x08, 8]);
    let policy = Policy::load(dir).unwrap();
    let w0: Vec<u8> = policy.network().layer_params(0).0.iter().flat_map(|v| v.to_le_bytes()).collect();
    assert!(bytes.windows(w0.len()).any(|w| w == w0.as_slice()), "layer 0's weights are not in the model");
}

#[test]
fn unexportable_policies_exit_2_naming_why() {
    pin_portable();
    let (_, dir) = &runs()[0];
    let copy = |name: &str| {
        let d = scratch("export_bad", name);
        for f in ["policy.safetensors", "policy.json"] {
            std::fs::copy(dir.join(f), d.join(f)).unwrap();
        }
        d
    };
    let out = scratch("export_bad", "out");
    // Non-finite weights.
    let nan = copy("nan");
    let policy = Policy::load(&nan).unwrap();
    let mut net = policy.network().clone();
    net.params_mut()[5] = f32::NAN;
    uav_rl::policy::save_policy(&nan.join("policy"), &net, &policy.meta).unwrap();
    fails_with(
        &["export", s(&nan), "--format", "c", "--out", s(&out)],
        &["policy.safetensors", "layers.0.weight[5]", "NaN", "finite"],
    );
    // An activation this code does not know.
    let act = copy("activation");
    let json = std::fs::read_to_string(act.join("policy.json")).unwrap().replacen("\"relu\"", "\"gelu\"", 1);
    std::fs::write(act.join("policy.json"), json).unwrap();
    fails_with(&["export", s(&act), "--format", "rust", "--out", s(&out)], &["policy.json", "gelu", "relu"]);
    // A corrupt weight file, a directory without a policy, a format that does not exist.
    let corrupt = copy("corrupt");
    std::fs::write(corrupt.join("policy.safetensors"), b"not a safetensors file").unwrap();
    fails_with(&["export", s(&corrupt), "--format", "onnx", "--out", s(&out)], &["policy.safetensors"]);
    let empty = scratch("export_bad", "empty");
    fails_with(&["export", s(&empty), "--format", "c", "--out", s(&out)], &["no policy.json", "run directory"]);
    fails_with(&["export", s(dir), "--format", "verilog", "--out", s(&out)], &["verilog", "c", "rust", "onnx"]);
    assert!(!out.join("uav_policy.c").exists(), "nothing is written for a bad input");
}

/// The README's figures: flash, RAM and instructions per inference on the Cortex-M4F for
/// the thesis's 3 x 32 actor and RL Zoo's [400, 300] actor. Not a check (run with
/// `--ignored --nocapture`); the numbers come from `arm-none-eabi-size`, `-fstack-usage`
/// and QEMU's instruction counting, so they are the same on every run.
#[test]
#[ignore]
fn figures_for_the_readme() {
    pin_portable();
    if !have("arm-none-eabi-gcc", "the figures") || !have("qemu-system-arm", "the figures") {
        return;
    }
    let base = scratch("export_figures", "runs");
    for (label, preset) in [("3 x 32 (thesis)", "thesis"), ("[400, 300] (zoo)", "zoo")] {
        let dir = base.join(preset);
        ok(&[
            "train",
            "pendulum",
            "--algo",
            "td3",
            "--preset",
            preset,
            "--steps",
            "400",
            "--set",
            "train.eval_every=0",
            "--set",
            "train.eval_episodes=1",
            "--quiet",
            "--out",
            s(&dir),
        ]);
        let out = scratch("export_figures", preset);
        ok(&["export", s(&dir), "--format", "c", "--out", s(&out)]);
        let (_, cost, startup, script) = harness(&out, "uav_policy");
        for opt in ["-O2", "-Os"] {
            let flags = ["-mcpu=cortex-m4", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard", "-mthumb", opt];
            let obj = out.join("uav_policy.o");
            run(Command::new("arm-none-eabi-gcc")
                .args(flags)
                .args(["-std=c99", "-fstack-usage", "-c"])
                .arg(out.join("uav_policy.c"))
                .arg("-o")
                .arg(&obj)
                .current_dir(&out));
            let size = run(Command::new("arm-none-eabi-size").arg(&obj));
            let su = std::fs::read_to_string(out.join("uav_policy.su")).unwrap();
            let elf = out.join("cost.elf");
            run(Command::new("arm-none-eabi-gcc")
                .args(flags)
                .args(["--specs=rdimon.specs", "-nostartfiles", "-T"])
                .arg(&script)
                .arg("-I")
                .arg(&out)
                .args([startup.clone(), out.join("uav_policy.c"), out.join("uav_policy_test.c"), cost.clone()])
                .args(["-lm", "-o"])
                .arg(&elf));
            let count = run(Command::new("qemu-system-arm")
                .args([
                    "-M",
                    "netduinoplus2",
                    "-nographic",
                    "-monitor",
                    "none",
                    "-icount",
                    "shift=0",
                    "-semihosting-config",
                    "enable=on,target=native",
                    "-kernel",
                ])
                .arg(&elf)
                .stdin(Stdio::null()));
            let n: f64 = count.split_whitespace().nth(1).unwrap().parse().unwrap();
            println!(
                "{label} {opt}:\n{size}{su}instructions per inference {n}, {:.1} us at 168 MHz (one instruction per cycle)\n",
                n / 168.0
            );
        }
    }
}
