//! Training of [`Svm`](super::Svm): one binary C-SVC problem per machine (one-vs-one
//! pairs, or one-vs-all "class k vs rest"), each solved by SMO ([`super::smo`], LIBSVM's
//! algorithm) in parallel, then gathered into the blocks of [`super::model`]: one shared
//! block (global transform, one γ, one support-vector pool: scikit-learn's
//! `StandardScaler` + `SVC`) or one block per machine (its own transform and γ: MATLAB's
//! `fitcecoc` with a `templateSVM`), as the [module docs](super) describe.

use super::config::{Multiclass, SvmConfig};
use super::kernel::Kernel;
use super::model::{Block, Fitted, Machine};
use super::smo::{self, CachedQ, DenseQ, Solution};
use crate::error::{ModelError, Result};
use crate::matrix::FeatureMatrix;
use crate::standardize::Standardizer;
use rayon::prelude::*;

/// One binary problem: the positive class, the negative one (`None` = the rest), the
/// training rows it uses and their signs (`+1` positive).
struct BinaryProblem {
    pos: u16,
    neg: Option<u16>,
    rows: Vec<usize>,
    signs: Vec<i8>,
}

/// One solved binary problem: its kernel and SMO solution and, in per-machine
/// configurations, the machine already made with its own block (its support vectors
/// only: the training rows are dropped as soon as the problem is solved, so a fit never
/// holds every machine's rows at once) and the constant columns its standardiser dropped.
struct BinaryFit {
    own: Option<(Machine, Block, usize)>,
    sol: Solution,
}

/// The global side of a fit: the transform fitted on all training rows (it also validates
/// the features when each machine has its own), the rows it gives when the machines share
/// it, and the one γ of a global configuration.
struct Global {
    scaler: Standardizer,
    /// Transformed training rows, `n × d` (empty under per-machine standardisation).
    z: Vec<f64>,
    d: usize,
    gamma: Option<f64>,
}

/// A support-vector pool being filled, each source row stored once.
struct PoolBuilder {
    /// Pool index of each source row (`u32::MAX`: not in the pool).
    index: Vec<u32>,
    vectors: Vec<f64>,
    d: usize,
}

/// What [`fit`] returns: the model, SMO iterations summed over machines, remarks.
pub(super) struct FitOutcome {
    pub(super) fitted: Fitted,
    pub(super) iterations: usize,
    pub(super) notes: Vec<String>,
}

/// Fits every machine of `cfg` on `train` (input already validated).
pub(super) fn fit(
    cfg: &SvmConfig,
    train: &FeatureMatrix,
    labels: &[u16],
    n_classes: usize,
) -> Result<FitOutcome> {
    let mut notes = Vec::new();
    let global = Global::fit(cfg, train, &mut notes)?;
    let problems = binary_problems(cfg.multiclass, labels, n_classes);
    let solved: Vec<BinaryFit> = problems
        .par_iter()
        .enumerate()
        .map(|(k, p)| solve_binary(cfg, train, &global, k, p))
        .collect::<Result<_>>()?;
    let (fitted, iterations) =
        assemble(cfg, train, global, &problems, solved, n_classes, &mut notes);
    Ok(FitOutcome {
        fitted,
        iterations,
        notes,
    })
}

impl Global {
    fn fit(cfg: &SvmConfig, train: &FeatureMatrix, notes: &mut Vec<String>) -> Result<Global> {
        let scaler = Standardizer::fit(train, cfg.standardize)?;
        if scaler.n_out() < train.cols() && !cfg.standardize_per_machine {
            notes.push(format!(
                "dropped {} constant feature(s)",
                train.cols() - scaler.n_out()
            ));
        }
        let z = if cfg.standardize_per_machine {
            Vec::new()
        } else {
            scaler.transform(train)?
        };
        let d = scaler.n_out();
        // One γ for all machines unless it is resolved per machine.
        let gamma = if cfg.per_machine() {
            None
        } else {
            cfg.gamma.resolve(&z, d)
        };
        Ok(Global {
            scaler,
            z,
            d,
            gamma,
        })
    }
}

/// The binary problems of the multiclass scheme, in machine order.
fn binary_problems(multiclass: Multiclass, labels: &[u16], n_classes: usize) -> Vec<BinaryProblem> {
    let n = labels.len();
    let mut problems = Vec::new();
    match multiclass {
        Multiclass::OneVsOne => {
            for a in 0..n_classes as u16 {
                for b in a + 1..n_classes as u16 {
                    let rows: Vec<usize> = (0..n)
                        .filter(|&i| labels[i] == a || labels[i] == b)
                        .collect();
                    let signs = rows
                        .iter()
                        .map(|&i| if labels[i] == a { 1 } else { -1 })
                        .collect();
                    problems.push(BinaryProblem {
                        pos: a,
                        neg: Some(b),
                        rows,
                        signs,
                    });
                }
            }
        }
        Multiclass::OneVsAll => {
            for a in 0..n_classes as u16 {
                let signs = labels
                    .iter()
                    .map(|&l| if l == a { 1 } else { -1 })
                    .collect();
                problems.push(BinaryProblem {
                    pos: a,
                    neg: None,
                    rows: (0..n).collect(),
                    signs,
                });
            }
        }
    }
    problems
}

/// Solves problem number `k`: its rows transformed, its γ, then SMO.
fn solve_binary(
    cfg: &SvmConfig,
    train: &FeatureMatrix,
    global: &Global,
    k: usize,
    p: &BinaryProblem,
) -> Result<BinaryFit> {
    let (scaler, rows) = machine_rows(cfg, train, global, &p.rows)?;
    let d = scaler.as_ref().map_or(global.d, Standardizer::n_out);
    let gamma = global
        .gamma
        .unwrap_or_else(|| cfg.gamma.resolve_binary(&rows, d, &p.signs, k));
    if !(gamma > 0.0 && gamma.is_finite()) {
        let allowed = "a positive finite number (fixed, or from the training rows' variance)";
        return Err(ModelError::parameter("SVM", "gamma", gamma, allowed));
    }
    let kernel = Kernel {
        kind: cfg.kernel,
        gamma,
        coef0: cfg.coef0,
    };
    let sol = smo_solve(cfg, &rows, d, &p.signs, kernel);
    let own = cfg.per_machine().then(|| {
        let own = scaler.unwrap_or_else(|| global.scaler.clone());
        let dropped = train.cols() - own.n_out();
        let (machine, block) = own_block(own, kernel, k, p, &sol, &rows);
        (machine, block, dropped)
    });
    Ok(BinaryFit { own, sol })
}

/// A machine's training rows `idx`, transformed: by its own standardiser (returned) under
/// per-machine standardisation, else copied from the global transform's rows.
fn machine_rows(
    cfg: &SvmConfig,
    train: &FeatureMatrix,
    global: &Global,
    idx: &[usize],
) -> Result<(Option<Standardizer>, Vec<f64>)> {
    if cfg.standardize_per_machine {
        let raw: Vec<f32> = idx
            .iter()
            .flat_map(|&i| train.row(i).iter().copied())
            .collect();
        let raw = FeatureMatrix::new(idx.len(), train.cols(), raw)?;
        let s = Standardizer::fit(&raw, cfg.standardize)?;
        let sub = s.transform(&raw)?;
        Ok((Some(s), sub))
    } else {
        let d = global.d;
        let sub = idx
            .iter()
            .flat_map(|&i| global.z[i * d..(i + 1) * d].iter().copied())
            .collect();
        Ok((None, sub))
    }
}

/// SMO on rows `x` (`m × d`) with signs `y`: the whole `Q` by one GEMM when it fits the
/// kernel cache ([`SvmConfig::cache_mb`], lowered under a memory budget to this thread's
/// share, [`terrabench_core::budget::cache_share`]), else tiles of rows on demand in a
/// cache of that size. Both give the same `Q` bit for bit, so the budget changes the
/// speed, never the fit.
fn smo_solve(cfg: &SvmConfig, x: &[f64], d: usize, y: &[i8], kernel: Kernel) -> Solution {
    let m = y.len();
    let budget = terrabench_core::budget::cache_share(
        cfg.cache_mb * (1 << 20),
        rayon::current_num_threads(),
    );
    let max_iter = 10_000_000usize.max(100 * m);
    if m * m * 8 <= budget {
        let mut q = DenseQ::new(kernel.gram(x, d), y);
        smo::solve(&mut q, y, cfg.c, cfg.c, cfg.eps, max_iter)
    } else {
        let mut q = CachedQ::new(x, d, y, kernel, budget);
        smo::solve(&mut q, y, cfg.c, cfg.c, cfg.eps, max_iter)
    }
}

/// Gathers the solved problems into machines and blocks, notes non-converged machines and
/// per-machine dropped columns; returns the SMO iterations summed over machines.
fn assemble(
    cfg: &SvmConfig,
    train: &FeatureMatrix,
    global: Global,
    problems: &[BinaryProblem],
    solved: Vec<BinaryFit>,
    n_classes: usize,
    notes: &mut Vec<String>,
) -> (Fitted, usize) {
    let per_machine = cfg.per_machine();
    let mut machines = Vec::with_capacity(solved.len());
    let mut blocks = Vec::new();
    let mut iterations = 0;
    // Global: one pool over the rows of `z`, shared by every machine.
    let mut shared = PoolBuilder::new(if per_machine { 0 } else { train.rows() }, global.d);
    for (fit, p) in solved.into_iter().zip(problems) {
        iterations += fit.sol.iterations;
        if !fit.sol.converged {
            notes.push(format!(
                "machine {} vs {:?}: SMO hit the iteration limit",
                p.pos, p.neg
            ));
        }
        match fit.own {
            // Per machine: its own pool over its own (transformed) rows.
            Some((machine, block, dropped)) => {
                if dropped > 0 && cfg.standardize_per_machine {
                    notes.push(format!(
                        "machine {} vs {:?}: dropped {dropped} constant feature(s)",
                        p.pos, p.neg,
                    ));
                }
                machines.push(machine);
                blocks.push(block);
            }
            None => machines.push(shared.machine(p, &fit.sol, |r| p.rows[r], &global.z)),
        }
    }
    if !per_machine {
        blocks.push(Block {
            scaler: global.scaler,
            kernel: Kernel {
                kind: cfg.kernel,
                gamma: global.gamma.expect("global gamma"),
                coef0: cfg.coef0,
            },
            pool: shared.vectors,
            first: 0,
            count: machines.len(),
        });
    }
    let fitted = Fitted {
        blocks,
        n_classes,
        machines,
    };
    (fitted, iterations)
}

/// Machine number `k` of a per-machine configuration, with its block: transform `scaler`,
/// `kernel` and a pool of its own over its (transformed) training rows `rows`.
fn own_block(
    scaler: Standardizer,
    kernel: Kernel,
    k: usize,
    p: &BinaryProblem,
    sol: &Solution,
    rows: &[f64],
) -> (Machine, Block) {
    let mut pool = PoolBuilder::new(p.rows.len(), scaler.n_out());
    let machine = pool.machine(p, sol, |r| r, rows);
    let block = Block {
        scaler,
        kernel,
        pool: pool.vectors,
        first: k,
        count: 1,
    };
    (machine, block)
}

impl PoolBuilder {
    /// An empty pool of `d`-wide vectors over `n_rows` source rows.
    fn new(n_rows: usize, d: usize) -> PoolBuilder {
        PoolBuilder {
            index: vec![u32::MAX; n_rows],
            vectors: Vec::new(),
            d,
        }
    }

    /// The machine for solution `sol` of problem `p`; its support vectors are added to the
    /// pool, local row `k` being row `src_row(k)` of `z` (`· × d`).
    fn machine(
        &mut self,
        p: &BinaryProblem,
        sol: &Solution,
        src_row: impl Fn(usize) -> usize,
        z: &[f64],
    ) -> Machine {
        let d = self.d;
        let mut sv = Vec::new();
        let mut coef = Vec::new();
        for (k, &a) in sol.alpha.iter().enumerate() {
            if a > 0.0 {
                let i = src_row(k);
                if self.index[i] == u32::MAX {
                    self.index[i] = (self.vectors.len() / d) as u32;
                    self.vectors.extend_from_slice(&z[i * d..(i + 1) * d]);
                }
                sv.push(self.index[i]);
                coef.push(a * p.signs[k] as f64);
            }
        }
        Machine {
            pos: p.pos,
            neg: p.neg,
            sv,
            coef,
            rho: sol.rho,
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::classifier::Classifier;
    use crate::matrix::FeatureMatrix;
    use crate::rng::SplitMix64;
    use crate::svm::kernel::every_kind;
    use crate::svm::{matlab_auto_scale, KernelKind, Svm, SvmConfig, MATLAB_AUTO_SEED};
    use crate::testdata::blobs;

    #[test]
    fn linear_separable_is_fitted_exactly_and_cached_tiles_give_the_same_fit() {
        let (x, y) = blobs(3, 2, 30, 8.0, 2);
        for kernel in every_kind(3) {
            let cfg = SvmConfig {
                kernel,
                c: 10.0,
                coef0: 1.0,
                ..SvmConfig::default()
            };
            let mut dense = Svm::new(cfg.clone());
            dense.fit(&x, &y, 3, None).unwrap();
            // A zero cache forces tiles on demand, two at a time: the same fit, bit for
            // bit, whatever the cache holds.
            let mut cached = Svm::new(SvmConfig { cache_mb: 0, ..cfg });
            let r = cached.fit(&x, &y, 3, Some((&x, &y))).unwrap();
            assert!(r.validation_accuracy.unwrap() > 0.97, "{kernel:?} {r:?}");
            let (a, b) = (
                dense.decision_function(&x).unwrap(),
                cached.decision_function(&x).unwrap(),
            );
            let bits = |m: &crate::matrix::Matrix| -> Vec<u32> {
                m.as_slice().iter().map(|v| v.to_bits()).collect()
            };
            assert_eq!(bits(&a), bits(&b), "{kernel:?}");
        }
    }

    #[test]
    fn invalid_parameters_are_errors() {
        let (x, y) = blobs(2, 2, 5, 4.0, 1);
        assert!(Svm::new(SvmConfig {
            c: 0.0,
            ..SvmConfig::default()
        })
        .fit(&x, &y, 2, None)
        .is_err());
        let poly0 = SvmConfig {
            kernel: KernelKind::Polynomial { degree: 0 },
            ..SvmConfig::default()
        };
        assert!(Svm::new(poly0).fit(&x, &y, 2, None).is_err());
    }

    #[test]
    fn per_machine_standardisation_uses_only_the_two_classes_rows() {
        // Class 2 sits far away on both features: a global z-score would be dominated by it.
        let (mut x, y) = blobs(3, 2, 40, 1.0, 5);
        for (i, _) in y.iter().enumerate().filter(|(_, &c)| c == 2) {
            x.row_mut(i).iter_mut().for_each(|v| *v += 1000.0);
        }
        let mut svm = Svm::new(SvmConfig::paper001());
        svm.fit(&x, &y, 3, None).unwrap();
        let f = svm.fitted.as_ref().unwrap();
        assert_eq!(f.blocks.len(), 3);
        for (b, mach) in f.blocks.iter().zip(&f.machines) {
            let (p, q) = (mach.pos, mach.neg.unwrap());
            let rows: Vec<&[f32]> = (0..x.rows())
                .filter(|&i| y[i] == p || y[i] == q)
                .map(|i| x.row(i))
                .collect();
            let nr = rows.len() as f64;
            for j in 0..2 {
                let mean = rows.iter().map(|r| r[j] as f64).sum::<f64>() / nr;
                let var = rows
                    .iter()
                    .map(|r| (r[j] as f64 - mean).powi(2))
                    .sum::<f64>()
                    / (nr - 1.0);
                assert!((b.scaler.mean[j] - mean).abs() < 1e-9 * (1.0 + mean.abs()));
                assert!((b.scaler.inv_std[j] * var.sqrt() - 1.0).abs() < 1e-9);
            }
            // Its γ is the heuristic on exactly those standardised rows (machine k's stream).
            let sub: Vec<f64> = (0..x.rows())
                .filter(|&i| y[i] == p || y[i] == q)
                .flat_map(|i| {
                    let r = FeatureMatrix::new(1, 2, x.row(i).to_vec()).unwrap();
                    b.scaler.transform(&r).unwrap()
                })
                .collect();
            let signs: Vec<i8> = (0..x.rows())
                .filter(|&i| y[i] == p || y[i] == q)
                .map(|i| if y[i] == p { 1 } else { -1 })
                .collect();
            let s = matlab_auto_scale(
                &sub,
                2,
                &signs,
                &mut SplitMix64::new(MATLAB_AUTO_SEED + b.first as u64),
            );
            assert!((b.kernel.gamma * s * s - 1.0).abs() < 1e-12);
        }
        // Global configuration: one block (one scaler over all rows, shared pool).
        let (x, y) = blobs(3, 2, 40, 3.0, 5);
        let mut g = Svm::new(SvmConfig::paper001_global());
        g.fit(&x, &y, 3, None).unwrap();
        let gf = g.fitted.as_ref().unwrap();
        assert_eq!((gf.blocks.len(), gf.blocks[0].count), (1, 3));
    }
}
