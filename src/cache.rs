//! A content-hash cache of expensive steps (meshing, Laplace solves, FE solves).
//!
//! A step's result is stored under `SHA-256(step name, step hash, inputs as JSON)`, where the
//! step hash covers every Rust source of the crate but the presentation code (build.rs lists it:
//! the report, the plots, the chapters' figures and tables, the command line, none of which a step
//! calls), so a result is reused only when both its inputs and the code that computes it are
//! unchanged. When a step is rerun the cache says
//! why: no earlier result, the code changed, or which input keys changed since the last run.
//! Results are stored as JSON: serde_json writes f64 in shortest round-trip form and, with its
//! `float_roundtrip` feature, reads it back exactly, so a cached value is bit-identical to the
//! computed one (without the feature its faster parser can be one ulp off, and the FE solves near
//! an instability amplify such ulps: a build that read a step from the cache differed from one
//! that computed it). Every result is also kept in memory for the rest of the
//! build, so a step shared by several chapters (the MG model of chapters 4-6) is computed once per
//! run even with the disk cache disabled (`--no-cache`). Within one process, two threads that
//! ask for the same step and inputs at once (tests of one binary sharing a cache folder) compute
//! it once: the second waits for the first and then reads its result.
//!
//! [`Context`] is the state a build's steps run in (the inputs folder, this cache, progress): the
//! chapters and the shared MG model take it alike.

use serde::{de::DeserializeOwned, Serialize};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::{Arc, Mutex, OnceLock, TryLockError};

/// One lock per step key hash, shared by every cache of the process.
fn key_lock(hash: &str) -> Arc<Mutex<()>> {
    static LOCKS: OnceLock<Mutex<BTreeMap<String, Arc<Mutex<()>>>>> = OnceLock::new();
    let locks = LOCKS.get_or_init(Default::default);
    let mut map = locks.lock().unwrap_or_else(|e| e.into_inner());
    map.entry(hash.to_string()).or_default().clone()
}

/// The inputs of `step` as JSON and the key hash `SHA-256(step, step hash, inputs)`.
fn key<K: Serialize>(step: &str, inputs: &K) -> (serde_json::Value, String) {
    let key_json = serde_json::to_value(inputs).expect("step inputs are serialisable");
    let source = env!("FASCICLE_STEP_HASH");
    let key_text = format!("{step}\n{source}\n{key_json}");
    let hash = sha256_hex(key_text.as_bytes());
    (key_json, hash)
}

/// The folder of `step`'s results under the cache folder `dir`.
fn step_dir(dir: &std::path::Path, step: &str) -> PathBuf {
    dir.join(step.replace(['/', '\\'], "_"))
}

/// The file of the result with key hash `hash` in a step folder.
fn entry_path(step_dir: &std::path::Path, hash: &str) -> PathBuf {
    step_dir.join(format!("{}.json", &hash[..24]))
}

/// The step cache of a build; `Cache::disabled()` computes everything.
#[derive(Debug)]
pub struct Cache {
    dir: Option<PathBuf>,
    log: Mutex<Vec<String>>,
    /// The wall seconds of every step computed in this build, in the order they finished.
    seconds: Mutex<Vec<(String, f64)>>,
    /// Results computed or read in this build, by key hash (JSON).
    memory: Mutex<BTreeMap<String, Vec<u8>>>,
}

impl Cache {
    pub fn new(dir: PathBuf) -> Cache {
        Cache {
            dir: Some(dir),
            log: Mutex::new(Vec::new()),
            seconds: Mutex::new(Vec::new()),
            memory: Mutex::new(Default::default()),
        }
    }

    pub fn disabled() -> Cache {
        Cache {
            dir: None,
            log: Mutex::new(Vec::new()),
            seconds: Mutex::new(Vec::new()),
            memory: Mutex::new(Default::default()),
        }
    }

    /// What the cache did in this build, one line per step.
    pub fn log(&self) -> Vec<String> {
        self.log.lock().map(|l| l.clone()).unwrap_or_default()
    }

    /// The wall seconds of each step computed in this build (for `timings.json`; not an output
    /// that is compared between runs).
    pub fn seconds(&self) -> Vec<(String, f64)> {
        self.seconds.lock().map(|l| l.clone()).unwrap_or_default()
    }

    /// `compute`, with its wall time noted under `step`.
    fn timed<T, E>(&self, step: &str, compute: impl FnOnce() -> Result<T, E>) -> Result<T, E> {
        let start = std::time::Instant::now();
        let value = compute()?;
        if let Ok(mut l) = self.seconds.lock() {
            l.push((step.to_string(), start.elapsed().as_secs_f64()));
        }
        Ok(value)
    }

    fn note(&self, line: String) {
        if let Ok(mut l) = self.log.lock() {
            l.push(line);
        }
    }

    /// Whether a result of `step` for `inputs` is at hand (in this build's memory or on disk), so
    /// that [`Cache::get_or_compute`] would not compute it.
    pub fn contains<K: Serialize>(&self, step: &str, inputs: &K) -> bool {
        let (_, hash) = key(step, inputs);
        if self.memory.lock().is_ok_and(|m| m.contains_key(&hash)) {
            return true;
        }
        self.dir
            .as_ref()
            .is_some_and(|dir| entry_path(&step_dir(dir, step), &hash).is_file())
    }

    /// Returns the cached result of `step` for `inputs`, or computes, stores and returns it.
    pub fn get_or_compute<K, T, E>(
        &self,
        step: &str,
        inputs: &K,
        compute: impl FnOnce() -> Result<T, E>,
    ) -> Result<T, E>
    where
        K: Serialize,
        T: Serialize + DeserializeOwned,
    {
        let (key_json, hash) = key(step, inputs);
        let source = env!("FASCICLE_STEP_HASH");
        let remembered = || {
            self.memory
                .lock()
                .ok()
                .and_then(|m| m.get(&hash).cloned())
                .and_then(|b| serde_json::from_slice::<T>(&b).ok())
        };
        let reused = |value: T| {
            self.note(format!(
                "{step}: reused the result computed earlier in this build"
            ));
            Ok(value)
        };
        if let Some(value) = remembered() {
            return reused(value);
        }
        // The step's lock keeps two requests from computing it twice. Only a thread outside the
        // rayon pool waits for it: a pool thread that waits (in a join or a parallel loop of a
        // computation that holds a step's lock) runs other queued jobs meanwhile, which may
        // request that same step, or one whose holder waits for a step this thread holds; such
        // a request computes the step itself (the same deterministic result) instead of waiting.
        let lock = key_lock(&hash);
        let _guard = if rayon::current_thread_index().is_some() {
            match lock.try_lock() {
                Ok(guard) => Some(guard),
                Err(TryLockError::Poisoned(e)) => Some(e.into_inner()),
                Err(TryLockError::WouldBlock) => None,
            }
        } else {
            Some(lock.lock().unwrap_or_else(|e| e.into_inner()))
        };
        // Computed by the holder of the lock while this request waited.
        if let Some(value) = remembered() {
            return reused(value);
        }
        let value = self.disk(step, source, &hash, &key_json, compute)?;
        if let (Ok(bytes), Ok(mut m)) = (serde_json::to_vec(&value), self.memory.lock()) {
            m.insert(hash, bytes);
        }
        Ok(value)
    }

    /// The disk layer of [`Cache::get_or_compute`].
    fn disk<T, E>(
        &self,
        step: &str,
        source: &str,
        hash: &str,
        key_json: &serde_json::Value,
        compute: impl FnOnce() -> Result<T, E>,
    ) -> Result<T, E>
    where
        T: Serialize + DeserializeOwned,
    {
        let Some(dir) = &self.dir else {
            let value = self.timed(step, compute)?;
            self.note(format!("{step}: computed (cache disabled)"));
            return Ok(value);
        };
        let step_dir = step_dir(dir, step);
        let path = entry_path(&step_dir, hash);
        if let Some(value) = std::fs::read(&path)
            .ok()
            .and_then(|b| serde_json::from_slice::<T>(&b).ok())
        {
            self.note(format!("{step}: reused the cached result"));
            return Ok(value);
        }
        let why = self.why_rerun(&step_dir, source, key_json);
        let value = self.timed(step, compute)?;
        self.note(format!("{step}: computed ({why})"));
        let stored = serde_json::to_vec(&value).ok();
        let latest =
            serde_json::to_vec(&serde_json::json!({"source": source, "inputs": key_json})).ok();
        if let (Some(stored), Some(latest)) = (stored, latest) {
            // A cache that cannot be written is only slower; never fail the build for it.
            let _ = std::fs::create_dir_all(&step_dir)
                .and_then(|_| crate::report::output::write_atomic(&path, stored))
                .and_then(|_| {
                    crate::report::output::write_atomic(&step_dir.join("latest.json"), latest)
                });
        }
        Ok(value)
    }

    fn why_rerun(
        &self,
        step_dir: &std::path::Path,
        source: &str,
        key: &serde_json::Value,
    ) -> String {
        let Some(latest) = std::fs::read(step_dir.join("latest.json"))
            .ok()
            .and_then(|b| serde_json::from_slice::<serde_json::Value>(&b).ok())
        else {
            return "no earlier result".into();
        };
        if latest["source"] != source {
            return "the code changed".into();
        }
        let mut changed = Vec::new();
        diff_keys("", &latest["inputs"], key, &mut changed);
        if changed.is_empty() {
            "no stored result for these inputs".into()
        } else {
            format!("inputs changed: {}", changed.join(", "))
        }
    }
}

fn diff_keys(
    prefix: &str,
    old: &serde_json::Value,
    new: &serde_json::Value,
    out: &mut Vec<String>,
) {
    match (old, new) {
        (serde_json::Value::Object(a), serde_json::Value::Object(b)) => {
            let mut keys: Vec<&String> = a.keys().chain(b.keys()).collect();
            keys.sort();
            keys.dedup();
            for k in keys {
                let p = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                diff_keys(
                    &p,
                    a.get(k).unwrap_or(&serde_json::Value::Null),
                    b.get(k).unwrap_or(&serde_json::Value::Null),
                    out,
                );
            }
        }
        (a, b) if a != b => out.push(if prefix.is_empty() {
            "(all)".into()
        } else {
            prefix.to_string()
        }),
        _ => {}
    }
}

/// SHA-256 of bytes, as lowercase hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    let digest = Sha256::digest(bytes);
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

/// The shared state of a build: where the inputs are (one folder per chapter and the shared MG
/// model's), the step cache, and whether to report progress. The chapters and the shared model
/// (`mg_model`) both run in it.
pub struct Context {
    /// The folder holding one folder per chapter (`chapters/` of the repository by default).
    pub chapters_dir: PathBuf,
    pub cache: Cache,
    pub quiet: bool,
}

impl Context {
    /// The folder of chapter `folder` (e.g. `ch3_ex_vivo`).
    pub fn chapter_dir(&self, folder: &str) -> PathBuf {
        self.chapters_dir.join(folder)
    }

    /// Prints a progress line unless quiet.
    pub fn say(&self, message: &str) {
        if !self.quiet {
            eprintln!("{message}");
        }
    }

    /// A progress bar of `len` steps (hidden when quiet).
    pub fn progress(&self, len: u64, what: &str) -> indicatif::ProgressBar {
        if self.quiet {
            return indicatif::ProgressBar::hidden();
        }
        let bar = indicatif::ProgressBar::new(len);
        bar.set_style(
            indicatif::ProgressStyle::with_template("  {msg:<28} [{bar:30}] {pos}/{len} {elapsed}")
                .expect("a valid progress template")
                .progress_chars("=> "),
        );
        bar.set_message(what.to_string());
        bar
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reuses_and_explains_reruns() {
        let dir = std::env::temp_dir().join(format!("fascicle-cache-test-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let cache = Cache::new(dir.clone());
        let mut calls = 0;
        let mut run = |n: u32| {
            cache
                .get_or_compute("square", &serde_json::json!({"n": n, "m": 1}), || {
                    calls += 1;
                    Ok::<_, ()>(n * n)
                })
                .unwrap()
        };
        assert_eq!(run(3), 9);
        assert_eq!(run(3), 9);
        assert_eq!(run(4), 16);
        assert_eq!(calls, 2);
        let log = cache.log();
        assert_eq!(log[0], "square: computed (no earlier result)");
        assert_eq!(
            log[1],
            "square: reused the result computed earlier in this build"
        );
        assert_eq!(log[2], "square: computed (inputs changed: n)");
        // A later build reads it from disk.
        let later = Cache::new(dir.clone());
        let v: u32 = later
            .get_or_compute("square", &serde_json::json!({"n": 3, "m": 1}), || {
                Err::<u32, ()>(())
            })
            .unwrap();
        assert_eq!(v, 9);
        assert_eq!(later.log()[0], "square: reused the cached result");
        // `contains` sees what is on disk (and in memory), for these inputs only.
        let fresh = Cache::new(dir.clone());
        assert!(fresh.contains("square", &serde_json::json!({"n": 4, "m": 1})));
        assert!(!fresh.contains("square", &serde_json::json!({"n": 5, "m": 1})));
        assert!(!fresh.contains("cube", &serde_json::json!({"n": 4, "m": 1})));
        let memory_only = Cache::disabled();
        assert!(!memory_only.contains("step", &1));
        memory_only
            .get_or_compute("step", &1, || Ok::<_, ()>(1))
            .unwrap();
        assert!(memory_only.contains("step", &1));
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// A pool thread that, while computing a step, is handed a request for the same step (as
    /// work stealing can do) computes it instead of waiting for its own lock; a thread outside
    /// the pool still waits, so two outside requests compute once.
    #[test]
    fn a_pool_thread_never_waits_for_a_step_lock() {
        let cache = Cache::disabled();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let nested = pool.install(|| {
                cache.get_or_compute("outer", &1, || {
                    cache.get_or_compute("outer", &1, || Ok::<_, ()>(7))
                })
            });
            let _ = tx.send(nested);
        });
        let got = rx
            .recv_timeout(std::time::Duration::from_secs(20))
            .expect("the nested request does not deadlock");
        assert_eq!(got, Ok(7));

        let shared = Arc::new(Cache::disabled());
        let calls = Arc::new(std::sync::atomic::AtomicUsize::new(0));
        let handles: Vec<_> = (0..2)
            .map(|_| {
                let (cache, calls) = (shared.clone(), calls.clone());
                std::thread::spawn(move || {
                    cache
                        .get_or_compute("slow", &2, || {
                            calls.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                            std::thread::sleep(std::time::Duration::from_millis(200));
                            Ok::<_, ()>(4)
                        })
                        .unwrap()
                })
            })
            .collect();
        for h in handles {
            assert_eq!(h.join().unwrap(), 4);
        }
        assert_eq!(calls.load(std::sync::atomic::Ordering::SeqCst), 1);
    }

    #[test]
    fn cached_floats_read_back_bit_for_bit() {
        let dir =
            std::env::temp_dir().join(format!("fascicle-cache-floats-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        // Deterministic doubles over many magnitudes (an LCG's bits turned into values).
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let values: Vec<f64> = (0..20_000)
            .map(|i| {
                state = state
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1_442_695_040_888_963_407);
                let unit = (state >> 11) as f64 / (1u64 << 53) as f64;
                (unit - 0.5) * 10f64.powi(i % 40 - 20)
            })
            .collect();
        let first = Cache::new(dir.clone());
        let computed = first
            .get_or_compute("floats", &1, || Ok::<_, ()>(values.clone()))
            .unwrap();
        let read: Vec<f64> = Cache::new(dir.clone())
            .get_or_compute("floats", &1, || Err::<Vec<f64>, ()>(()))
            .unwrap();
        let _ = std::fs::remove_dir_all(&dir);
        let differing = computed
            .iter()
            .zip(&read)
            .filter(|(a, b)| a.to_bits() != b.to_bits())
            .count();
        assert_eq!(
            differing,
            0,
            "{differing} of {} values changed",
            values.len()
        );
    }

    #[test]
    fn a_disabled_cache_computes_each_step_once_per_build() {
        let cache = Cache::disabled();
        let mut calls = 0;
        for _ in 0..3 {
            let v = cache
                .get_or_compute("step", &7, || {
                    calls += 1;
                    Ok::<_, ()>(49)
                })
                .unwrap();
            assert_eq!(v, 49);
        }
        assert_eq!(calls, 1);
        assert_eq!(cache.log()[0], "step: computed (cache disabled)");
    }
}
