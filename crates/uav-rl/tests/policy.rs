//! The policy file: what is loaded acts exactly like the live actor, without allocating.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use uav_rl::algo::{Td3, Td3Config};
use uav_rl::policy::{POLICY_FORMAT_VERSION, Policy, PolicyHead, PolicyMeta, save_policy};
use uav_rl::replay::{Batch, ReplayBuffer};

/// Counts allocations per thread, so a test can prove a call allocates nothing while
/// other tests run on other threads.
struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

// SAFETY: every call is forwarded unchanged to the system allocator; the only addition is
// a thread-local counter with a const initialiser, which never allocates.
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn trained_td3() -> Td3 {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let config = Td3Config { actor_hidden: vec![16, 16], critic_hidden: vec![16, 16], ..Td3Config::default() };
    let mut agent = Td3::new(config, 3, 1, &mut rng);
    let mut buffer = ReplayBuffer::new(3, 1, 100);
    for i in 0..100 {
        let x = i as f32 / 100.0;
        buffer.push(&[x, -x, 0.5 * x], &[x - 0.5], -x, &[x, x, x], false);
    }
    let mut batch = Batch::default();
    for _ in 0..50 {
        buffer.sample(16, &mut rng, &mut batch);
        agent.update(&batch, &mut rng);
    }
    agent
}

fn meta(agent: &Td3) -> PolicyMeta {
    PolicyMeta {
        format_version: POLICY_FORMAT_VERSION,
        task: "pendulum".into(),
        algorithm: "td3".into(),
        seed: 11,
        obs_dim: 3,
        action_dim: 1,
        layers: agent.actor.layers().to_vec(),
        head: PolicyHead::Deterministic,
        action_low: vec![-2.0],
        action_high: vec![2.0],
        config: serde_json::json!({"note": "test"}),
        weights_digest: None,
    }
}

#[test]
fn loaded_policy_is_bit_identical_and_allocation_free() {
    let mut agent = trained_td3();
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("policy_test");
    std::fs::create_dir_all(&dir).unwrap();
    let stem = dir.join("policy");
    save_policy(&stem, &agent.actor, &meta(&agent)).unwrap();
    let mut policy = Policy::load(&dir).unwrap();
    assert_eq!(policy.network().params(), agent.actor.params());
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut live = [0.0f32];
    let mut loaded = [0.0f32];
    for _ in 0..200 {
        let obs: [f32; 3] = [
            rand::RngExt::random_range(&mut rng, -1.0..1.0),
            rand::RngExt::random_range(&mut rng, -1.0..1.0),
            rand::RngExt::random_range(&mut rng, -8.0..8.0),
        ];
        agent.act(&obs, &mut live);
        policy.act(&obs, &mut loaded);
        assert_eq!(live[0].to_bits(), loaded[0].to_bits());
    }
    let obs = [0.3f32, -0.2, 1.0];
    // The counter itself works: a fresh Vec counts.
    let probe = allocations();
    let v = std::hint::black_box(vec![1u8; 16]);
    assert!(allocations() > probe);
    drop(v);
    let before = allocations();
    for _ in 0..1000 {
        policy.act(&obs, &mut loaded);
        policy.act_physical(&obs, &mut loaded);
    }
    assert_eq!(allocations() - before, 0, "Policy::act allocated");
    // Physical scaling: [-1, 1] onto [-2, 2].
    policy.act(&obs, &mut live);
    policy.act_physical(&obs, &mut loaded);
    assert_eq!(loaded[0], -2.0 + (live[0] + 1.0) * 0.5 * 4.0);
}

#[test]
fn same_network_same_bytes_and_bad_files_are_named() {
    let agent = trained_td3();
    let a = uav_rl::policy::actor_to_safetensors(&agent.actor).unwrap();
    let b = uav_rl::policy::actor_to_safetensors(&agent.actor.clone()).unwrap();
    assert_eq!(a, b);
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("policy_bad");
    std::fs::create_dir_all(&dir).unwrap();
    let stem = dir.join("policy");
    save_policy(&stem, &agent.actor, &meta(&agent)).unwrap();
    std::fs::write(dir.join("policy.safetensors"), b"garbage").unwrap();
    let e = Policy::load(&dir).unwrap_err().to_string();
    assert!(e.contains("policy.safetensors"), "{e}");
    std::fs::remove_file(dir.join("policy.json")).unwrap();
    let e = Policy::load(&dir).unwrap_err().to_string();
    assert!(e.contains("policy.json"), "{e}");
}
