//! The swarm's state in flat, preallocated buffers (particle-major,
//! `swarm_size × dim`), so that an iteration allocates nothing.

use crate::settings::{fitness, BoundHandling, Settings};
use nlp::{Evaluation, Problem};
use rand::Rng;
use rayon::prelude::*;

/// `a` ranks strictly before `b`; a NaN fitness never ranks before anything
/// and everything else ranks before NaN, so a NaN cannot hold the lead.
pub(crate) fn improves(a: f64, b: f64) -> bool {
    a < b || (b.is_nan() && !a.is_nan())
}

/// Particles per [`Problem::evaluate_many`] call: two batches per thread,
/// so that a problem simulating several points side by side keeps its
/// lanes full while the threads still share the work.
fn batch_size(particles: usize, threads: usize) -> usize {
    particles.div_ceil(2 * threads.max(1)).max(1)
}

pub(crate) struct Swarm<'a> {
    dim: usize,
    lower: &'a [f64],
    upper: &'a [f64],
    /// Largest speed of each variable, `velocity_clamp * range`.
    vmax: Vec<f64>,
    positions: Vec<f64>,
    velocities: Vec<f64>,
    evaluations: Vec<Evaluation>,
    best_positions: Vec<f64>,
    best_evaluations: Vec<Evaluation>,
    best_fitness: Vec<f64>,
    /// Particle whose personal best is the global best.
    leader: usize,
    /// What a component leaving the box does (the paper's by default).
    pub(crate) bound_handling: BoundHandling,
    /// Radius of the ring neighbourhood; 0 for the whole swarm.
    pub(crate) neighbourhood: usize,
    /// Whose personal best pulls each particle (see `elect_social_attractors`).
    attractors: Vec<usize>,
    /// One particle's `r1, r2` draws of [`Swarm::step`].
    draws: Vec<u64>,
}

impl<'a> Swarm<'a> {
    /// Scatters the swarm uniformly in the box with uniform velocities in
    /// `±vmax`. Draws, in order, for each particle and each variable: the
    /// position, then the velocity. `initial` (already inside the box)
    /// replaces particle 0's position after its draws, so the rest of the
    /// stream does not depend on whether it is given.
    pub(crate) fn new<R: Rng>(
        lower: &'a [f64],
        upper: &'a [f64],
        vmax: Vec<f64>,
        swarm_size: usize,
        initial: Option<&[f64]>,
        rng: &mut R,
    ) -> Self {
        let dim = lower.len();
        let mut positions = Vec::with_capacity(swarm_size * dim);
        let mut velocities = Vec::with_capacity(swarm_size * dim);
        for _ in 0..swarm_size {
            for j in 0..dim {
                let x = lower[j] + rng.random::<f64>() * (upper[j] - lower[j]);
                positions.push(x.min(upper[j]));
                velocities.push((2.0 * rng.random::<f64>() - 1.0) * vmax[j]);
            }
        }
        if let Some(x0) = initial {
            positions[..dim].copy_from_slice(x0);
        }
        let unset = Evaluation {
            objective: f64::NAN,
            violation: f64::NAN,
        };
        Swarm {
            dim,
            lower,
            upper,
            vmax,
            best_positions: positions.clone(),
            positions,
            velocities,
            evaluations: vec![unset; swarm_size],
            best_evaluations: vec![unset; swarm_size],
            bound_handling: BoundHandling::Absorb,
            neighbourhood: 0,
            attractors: vec![0; swarm_size],
            draws: Vec::new(),
            best_fitness: vec![f64::NAN; swarm_size],
            leader: 0,
        }
    }

    /// Evaluates every particle in parallel, in batches
    /// ([`Problem::evaluate_many`], [`batch_size`]). Each result lands in
    /// its own slot and does not depend on its batch, so the outcome does
    /// not depend on the thread count.
    pub(crate) fn evaluate<P: Problem + ?Sized>(&mut self, problem: &P) {
        self.evaluate_batches(problem, |_| f64::INFINITY);
    }

    /// [`Swarm::evaluate`], each particle within the violation beyond
    /// which it cannot improve on its personal best
    /// ([`crate::violation_budget`]), so that a problem may cut short a
    /// simulation that has already lost; the swarm's choices are those of
    /// full evaluations. `full` evaluates every particle completely (the
    /// last iteration, whose evaluations the outcome exports).
    pub(crate) fn evaluate_within<P: Problem + ?Sized>(
        &mut self,
        problem: &P,
        settings: &Settings,
        full: bool,
    ) {
        if full {
            return self.evaluate(problem);
        }
        self.evaluate_batches(problem, |best| crate::violation_budget(best, settings));
    }

    /// Evaluates the particles in batches, particle `i` within
    /// `budget(its best fitness)`.
    fn evaluate_batches<P: Problem + ?Sized>(
        &mut self,
        problem: &P,
        budget: impl Fn(f64) -> f64 + Sync,
    ) {
        let batch = batch_size(self.evaluations.len(), rayon::current_num_threads());
        self.evaluations
            .par_chunks_mut(batch)
            .zip(self.positions.par_chunks(batch * self.dim))
            .zip(self.best_fitness.par_chunks(batch))
            .for_each(|((out, xs), best)| {
                let budgets: Vec<f64> = best.iter().map(|&f| budget(f)).collect();
                problem.evaluate_many(xs, &budgets, out);
            });
    }

    /// Takes the evaluated initial swarm as the personal bests and elects
    /// the leader (the lowest index among the fittest).
    pub(crate) fn adopt_initial_bests(&mut self, settings: &Settings) {
        self.best_positions.copy_from_slice(&self.positions);
        self.best_evaluations.copy_from_slice(&self.evaluations);
        for (f, e) in self.best_fitness.iter_mut().zip(&self.evaluations) {
            *f = fitness(e, settings);
        }
        self.leader = 0;
        for i in 1..self.best_fitness.len() {
            if improves(self.best_fitness[i], self.best_fitness[self.leader]) {
                self.leader = i;
            }
        }
    }

    /// Replaces, in index order, each personal best the latest evaluation
    /// strictly improves on, and the leader likewise, so that ties keep the
    /// earlier particle and the earlier iteration.
    pub(crate) fn update_bests(&mut self, settings: &Settings) {
        let d = self.dim;
        for i in 0..self.evaluations.len() {
            let f = fitness(&self.evaluations[i], settings);
            if !improves(f, self.best_fitness[i]) {
                continue;
            }
            self.best_fitness[i] = f;
            self.best_evaluations[i] = self.evaluations[i];
            self.best_positions[i * d..(i + 1) * d]
                .copy_from_slice(&self.positions[i * d..(i + 1) * d]);
            if improves(f, self.best_fitness[self.leader]) {
                self.leader = i;
            }
        }
    }

    /// Moves every particle by Eqs. 20–21 with inertia `w`, each pulled
    /// towards its social attractor (the leader, or its ring's best). Draws, in order,
    /// for each particle and each variable: `r1`, then `r2`, then (only under
    /// [`BoundHandling::Redraw`] and only if the component left its box) its
    /// new position. Under absorb and reflect, which draw nothing more, a
    /// particle's draws are taken at once and [`move_in_box`] moves it
    /// without branches; the stream and every value are the same.
    pub(crate) fn step<R: Rng>(&mut self, w: f64, c1: f64, c2: f64, rng: &mut R) {
        let d = self.dim;
        let handling = self.bound_handling;
        self.elect_social_attractors();
        self.draws.resize(2 * d, 0);
        let particles = self
            .positions
            .chunks_exact_mut(d)
            .zip(self.velocities.chunks_exact_mut(d))
            .zip(self.best_positions.chunks_exact(d));
        let limits = (&self.vmax[..], self.lower, self.upper);
        for (((xs, vs), pbest), &a) in particles.zip(&self.attractors) {
            let gbest = &self.best_positions[a * d..(a + 1) * d];
            let (state, bests, weights) = ((xs, vs), (pbest, gbest), (w, c1, c2));
            match handling {
                BoundHandling::Absorb | BoundHandling::Reflect => {
                    rng.fill(&mut self.draws[..]);
                    let pull = Pull {
                        reflect: handling == BoundHandling::Reflect,
                        bests,
                        limits,
                        draws: &self.draws,
                        weights,
                    };
                    move_particle(state, pull);
                }
                BoundHandling::Redraw => move_redrawing(state, bests, limits, weights, rng),
            }
        }
    }

    /// Sets, for each particle, whose personal best pulls it in Eq. 20's
    /// social term: the leader, or with a ring of radius `neighbourhood`
    /// the fittest personal best among the particle and its neighbours
    /// (ties keep the first of `i − k, …, i + k`).
    fn elect_social_attractors(&mut self) {
        let n = self.best_fitness.len();
        let k = self.neighbourhood;
        if k == 0 || 2 * k + 1 >= n {
            self.attractors.fill(self.leader);
            return;
        }
        for i in 0..n {
            let mut best = (i + n - k) % n;
            for offset in 1..=2 * k {
                let j = (i + n - k + offset) % n;
                if improves(self.best_fitness[j], self.best_fitness[best]) {
                    best = j;
                }
            }
            self.attractors[i] = best;
        }
    }

    /// Number of particles whose latest evaluation is feasible.
    pub(crate) fn feasible_particles(&self) -> usize {
        self.evaluations.iter().filter(|e| e.is_feasible()).count()
    }

    pub(crate) fn best_fitness(&self) -> f64 {
        self.best_fitness[self.leader]
    }

    pub(crate) fn best_evaluation(&self) -> Evaluation {
        self.best_evaluations[self.leader]
    }

    pub(crate) fn best_position(&self) -> &[f64] {
        let g = self.leader * self.dim;
        &self.best_positions[g..g + self.dim]
    }

    /// Latest positions, one `Vec` per particle, and their evaluations.
    pub(crate) fn into_final(self) -> (Vec<Vec<f64>>, Vec<Evaluation>) {
        let positions = self.positions.chunks_exact(self.dim).map(<[f64]>::to_vec);
        (positions.collect(), self.evaluations)
    }
}

/// Eqs. 20–21 for one particle under [`BoundHandling::Redraw`], drawing
/// `r1`, `r2` and, for a component that left its box, its new position.
fn move_redrawing<R: Rng>(
    (xs, vs): (&mut [f64], &mut [f64]),
    (pbest, gbest): (&[f64], &[f64]),
    (vmax, lower, upper): (&[f64], &[f64], &[f64]),
    (w, c1, c2): (f64, f64, f64),
    rng: &mut R,
) {
    for j in 0..xs.len() {
        let (x, v) = (&mut xs[j], &mut vs[j]);
        let draws: (f64, f64) = (rng.random(), rng.random());
        let speed = speed_of((*x, *v), (pbest[j], gbest[j]), draws, vmax[j], (w, c1, c2));
        let moved = *x + speed;
        let (lo, hi) = (lower[j], upper[j]);
        (*x, *v) = if (lo..=hi).contains(&moved) {
            (moved, speed)
        } else {
            redraw_within((lo, hi), rng)
        };
    }
}

/// What moves one particle under absorb and reflect, besides its position
/// and velocity: its own and its social attractor's best positions, every
/// component's velocity clamp and box, its `r1, r2` draws (`2·dim` of
/// them) and Eq. 20's weights `(w, c1, c2)`.
#[derive(Clone, Copy)]
struct Pull<'a> {
    reflect: bool,
    bests: (&'a [f64], &'a [f64]),
    limits: (&'a [f64], &'a [f64], &'a [f64]),
    draws: &'a [u64],
    weights: (f64, f64, f64),
}

/// [`move_in_box`], reflecting or absorbing, compiled for AVX2 where the
/// processor has it: four components per instruction instead of two, the
/// same operations, so the same values to the bit.
fn move_particle(state: (&mut [f64], &mut [f64]), pull: Pull<'_>) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor has AVX2, checked just above.
        return unsafe { move_particle_avx2(state, pull) };
    }
    move_particle_portable(state, pull);
}

/// [`move_particle`] compiled for AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn move_particle_avx2(state: (&mut [f64], &mut [f64]), pull: Pull<'_>) {
    move_particle_portable(state, pull);
}

/// [`move_particle`] in the build's own instruction set.
#[inline(always)]
fn move_particle_portable(state: (&mut [f64], &mut [f64]), pull: Pull<'_>) {
    if pull.reflect {
        move_in_box::<true>(state, pull);
    } else {
        move_in_box::<false>(state, pull);
    }
}

/// Eqs. 20–21 for one particle moved by `pull` (its `r1, r2` draws among
/// it), a component leaving its box absorbed or (`REFLECT`) reflected
/// ([`outside_box`]): both outcomes computed and one kept, so that the
/// loop has no branch.
#[inline(always)]
fn move_in_box<const REFLECT: bool>((xs, vs): (&mut [f64], &mut [f64]), pull: Pull<'_>) {
    let Pull {
        bests: (pbest, gbest),
        limits: (vmax, lower, upper),
        draws,
        weights: (w, c1, c2),
        ..
    } = pull;
    let limits = vmax.iter().zip(lower).zip(upper);
    let bests = pbest.iter().zip(gbest);
    let state = xs.iter_mut().zip(vs.iter_mut());
    let components = state.zip(bests).zip(limits).zip(draws.chunks_exact(2));
    for ((((x, v), (&pb, &gb)), ((&vmax, &lo), &hi)), r) in components {
        let draws = (unit(r[0]), unit(r[1]));
        let speed = speed_of((*x, *v), (pb, gb), draws, vmax, (w, c1, c2));
        let moved = *x + speed;
        let (out_x, out_v) = outside_box::<REFLECT>(moved, speed, (lo, hi));
        let inside = lo <= moved && moved <= hi;
        *x = if inside { moved } else { out_x };
        *v = if inside { speed } else { out_v };
    }
}

/// Eq. 20: the velocity of a component at `x` moving at `v`, pulled
/// towards its bests by the draws `r1, r2`, clamped to `±vmax`.
#[inline(always)]
fn speed_of(
    (x, v): (f64, f64),
    (pbest, gbest): (f64, f64),
    (r1, r2): (f64, f64),
    vmax: f64,
    (w, c1, c2): (f64, f64, f64),
) -> f64 {
    let pull = c1 * r1 * (pbest - x) + c2 * r2 * (gbest - x);
    within(w * v + pull, -vmax, vmax)
}

/// Position and velocity of a component that moved to `moved` outside
/// `[lo, hi]` with velocity `speed`: on the nearest bound at rest
/// ([`BoundHandling::Absorb`]), or (`REFLECT`) mirrored back into the box
/// with its velocity reversed ([`BoundHandling::Reflect`]).
#[inline(always)]
fn outside_box<const REFLECT: bool>(moved: f64, speed: f64, (lo, hi): (f64, f64)) -> (f64, f64) {
    let nearest = within(moved, lo, hi);
    if REFLECT {
        (within(2.0 * nearest - moved, lo, hi), -speed)
    } else {
        (nearest, 0.0)
    }
}

/// `f64::clamp` without its check that `lo ≤ hi` (the caller's bounds
/// are validated), so that a loop of them can run without a branch: the
/// same comparisons in the same order, so the same value to the bit.
#[inline(always)]
fn within(v: f64, lo: f64, hi: f64) -> f64 {
    let v = if v < lo { lo } else { v };
    if v > hi {
        hi
    } else {
        v
    }
}

/// `rand`'s uniform `f64` in [0, 1) from one `u64` draw: its top 53 bits
/// times 2⁻⁵³. Written without the `u64` to `f64` conversion, which x86
/// has for one value at a time only: the top 32 and the next 21 bits each
/// become a double through the exponent of 2⁵² (exact below 2⁵²), and the
/// two scaled parts occupy disjoint bits, so their sum is exact and equals
/// the conversion to the bit (a test).
#[inline(always)]
fn unit(draw: u64) -> f64 {
    const TWO_52: f64 = 4_503_599_627_370_496.0;
    let exponent = TWO_52.to_bits();
    let high = f64::from_bits((draw >> 32) | exponent) - TWO_52;
    let low = f64::from_bits(((draw >> 11) & 0x1f_ffff) | exponent) - TWO_52;
    high * (1.0 / 4_294_967_296.0) + low * (1.0 / TWO_52 / 2.0)
}

/// Position and velocity of a component that left its box `[lo, hi]`
/// under [`BoundHandling::Redraw`]: a new position drawn uniformly inside
/// the box, at rest.
fn redraw_within<R: Rng>((lo, hi): (f64, f64), rng: &mut R) -> (f64, f64) {
    let x = lo + rng.random::<f64>() * (hi - lo);
    (x.min(hi), 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    struct Sum {
        lo: Vec<f64>,
        hi: Vec<f64>,
    }

    impl Problem for Sum {
        fn bounds(&self) -> nlp::Bounds<'_> {
            nlp::Bounds {
                lower: &self.lo,
                upper: &self.hi,
            }
        }
        fn evaluate(&self, x: &[f64]) -> Evaluation {
            Evaluation {
                objective: x.iter().sum(),
                violation: 0.0,
            }
        }
    }

    #[test]
    fn nan_never_leads() {
        assert!(improves(1.0, f64::NAN));
        assert!(improves(f64::INFINITY, f64::NAN));
        assert!(!improves(f64::NAN, 1.0));
        assert!(!improves(f64::NAN, f64::NAN));
        assert!(!improves(1.0, 1.0));
        assert!(improves(0.5, 1.0));
    }

    #[test]
    fn velocities_stay_clamped_and_positions_inside_the_box() {
        let p = Sum {
            lo: vec![-1.0, 0.0, 5.0],
            hi: vec![1.0, 10.0, 5.0],
        };
        let vmax: Vec<f64> = p.lo.iter().zip(&p.hi).map(|(l, h)| 0.1 * (h - l)).collect();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut swarm = Swarm::new(&p.lo, &p.hi, vmax.clone(), 20, None, &mut rng);
        let settings = Settings::default();
        swarm.evaluate(&p);
        swarm.adopt_initial_bests(&settings);
        let mut largest = [0.0f64; 3];
        for _ in 0..50 {
            swarm.step(1.5, 2.0, 2.0, &mut rng);
            swarm.evaluate(&p);
            swarm.update_bests(&settings);
            for (k, (x, v)) in swarm.positions.iter().zip(&swarm.velocities).enumerate() {
                let j = k % 3;
                assert!(v.abs() <= vmax[j], "v = {v}, vmax = {}", vmax[j]);
                assert!(p.lo[j] <= *x && *x <= p.hi[j]);
                largest[j] = largest[j].max(v.abs());
            }
        }
        assert!(largest[0] > 0.9 * vmax[0], "the clamp was never reached");
        assert_eq!(largest[2], 0.0);
    }

    #[test]
    fn a_particle_leaving_the_box_stops_on_the_nearest_bound() {
        let p = Sum {
            lo: vec![0.0; 3],
            hi: vec![1.0; 3],
        };
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let mut swarm = Swarm::new(&p.lo, &p.hi, vec![1.0; 3], 1, None, &mut rng);
        swarm.positions.copy_from_slice(&[0.5, 0.5, 0.5]);
        swarm.velocities.copy_from_slice(&[-0.75, 0.25, 0.75]);
        swarm.step(1.0, 0.0, 0.0, &mut rng);
        assert_eq!(swarm.positions, [0.0, 0.75, 1.0]);
        assert_eq!(swarm.velocities, [0.0, 0.25, 0.0]);
    }

    #[test]
    fn reflect_mirrors_and_redraw_lands_inside_the_box() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let b = (0.0, 1.0);
        assert_eq!(outside_box::<false>(1.25, 0.5, b), (1.0, 0.0));
        assert_eq!(outside_box::<true>(1.25, 0.5, b), (0.75, -0.5));
        assert_eq!(outside_box::<true>(-0.5, -0.75, b), (0.5, 0.75));
        assert_eq!(outside_box::<true>(3.0, 2.5, b).0, 0.0);
        for _ in 0..100 {
            let (x, v) = redraw_within(b, &mut rng);
            assert!((0.0..=1.0).contains(&x) && v == 0.0);
        }
    }

    /// Every draw converts to the `f64` that `rand` makes of it, to the
    /// bit: the edges of both parts and random draws.
    #[test]
    fn a_draw_becomes_rands_unit_double() {
        let reference = |d: u64| (d >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let edges = [
            0,
            1,
            (1 << 11) - 1,
            1 << 11,
            (1 << 32) - 1,
            1 << 32,
            u64::MAX,
        ];
        let draws = edges
            .into_iter()
            .chain((0..100_000).map(|_| rng.random::<u64>()));
        for d in draws {
            assert_eq!(unit(d).to_bits(), reference(d).to_bits(), "draw {d:#x}");
        }
        let mut stream = ChaCha8Rng::seed_from_u64(6);
        let mut again = ChaCha8Rng::seed_from_u64(6);
        for _ in 0..1000 {
            assert_eq!(
                unit(stream.random()).to_bits(),
                again.random::<f64>().to_bits()
            );
        }
    }

    /// The branch-free move, in the portable build and in the AVX2 one
    /// where the processor has it, gives, to the bit, what drawing `r1, r2`
    /// one at a time from the same stream and handling each component that
    /// leaves its box by the rule written out with `f64::clamp` gives
    /// (the loop before the branch-free move), and it consumes the same
    /// draws: over random particles, about half their components leaving
    /// the box, some landing on a bound exactly.
    #[test]
    fn the_branch_free_move_is_the_component_by_component_rule() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let dim = 37;
        for handling in [BoundHandling::Absorb, BoundHandling::Reflect] {
            for round in 0..200 {
                let lower: Vec<f64> = (0..dim).map(|_| rng.random_range(-5.0..0.0)).collect();
                let upper: Vec<f64> = lower
                    .iter()
                    .map(|l| l + rng.random_range(0.0..4.0))
                    .collect();
                let vmax: Vec<f64> = (0..dim).map(|_| rng.random_range(0.0..6.0)).collect();
                let inside = |j: usize, rng: &mut ChaCha8Rng| rng.random_range(lower[j]..=upper[j]);
                let mut xs: Vec<f64> = (0..dim).map(|j| inside(j, &mut rng)).collect();
                let mut vs: Vec<f64> = (0..dim).map(|_| rng.random_range(-6.0..6.0)).collect();
                let mut pbest: Vec<f64> = (0..dim).map(|j| inside(j, &mut rng)).collect();
                let mut gbest: Vec<f64> = (0..dim).map(|j| inside(j, &mut rng)).collect();
                // Two components at rest on a bound: they move to it exactly.
                for (j, at) in [
                    (round % dim, lower[round % dim]),
                    ((round + 1) % dim, upper[(round + 1) % dim]),
                ] {
                    (xs[j], vs[j], pbest[j], gbest[j]) = (at, 0.0, at, at);
                }
                let (w, c1, c2) = (0.7, 1.4, 1.6);
                let seed = rng.random::<u64>();
                let mut reference = ChaCha8Rng::seed_from_u64(seed);
                let (mut x_ref, mut v_ref) = (xs.clone(), vs.clone());
                for j in 0..dim {
                    let (r1, r2): (f64, f64) = (reference.random(), reference.random());
                    let (x, v) = (x_ref[j], v_ref[j]);
                    let pull = c1 * r1 * (pbest[j] - x) + c2 * r2 * (gbest[j] - x);
                    let speed = (w * v + pull).clamp(-vmax[j], vmax[j]);
                    let moved = x + speed;
                    let b = (lower[j], upper[j]);
                    let nearest = moved.clamp(b.0, b.1);
                    (x_ref[j], v_ref[j]) = if (b.0..=b.1).contains(&moved) {
                        (moved, speed)
                    } else if handling == BoundHandling::Reflect {
                        ((2.0 * nearest - moved).clamp(b.0, b.1), -speed)
                    } else {
                        (nearest, 0.0)
                    };
                }
                let (mut xp, mut vp) = (xs.clone(), vs.clone());
                let mut stream = ChaCha8Rng::seed_from_u64(seed);
                let mut draws = vec![0; 2 * dim];
                stream.fill(&mut draws[..]);
                let state = (&mut xs[..], &mut vs[..]);
                let limits = (&vmax[..], &lower[..], &upper[..]);
                let bests = (&pbest[..], &gbest[..]);
                let pull = Pull {
                    reflect: handling == BoundHandling::Reflect,
                    bests,
                    limits,
                    draws: &draws,
                    weights: (w, c1, c2),
                };
                move_particle_portable((&mut xp, &mut vp), pull);
                move_particle(state, pull);
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                for (x, v) in [(&xs, &vs), (&xp, &vp)] {
                    assert_eq!(bits(x), bits(&x_ref), "{handling:?}, round {round}");
                    assert_eq!(bits(v), bits(&v_ref), "{handling:?}, round {round}");
                }
                assert_eq!(stream.random::<u64>(), reference.random::<u64>());
            }
        }
    }

    #[test]
    fn the_leader_is_the_fittest_personal_best() {
        let p = Sum {
            lo: vec![0.0; 2],
            hi: vec![1.0; 2],
        };
        let vmax = vec![1.0; 2];
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let mut swarm = Swarm::new(&p.lo, &p.hi, vmax, 15, None, &mut rng);
        let settings = Settings::default();
        swarm.evaluate(&p);
        swarm.adopt_initial_bests(&settings);
        for _ in 0..10 {
            swarm.step(0.7, 2.0, 2.0, &mut rng);
            swarm.evaluate(&p);
            swarm.update_bests(&settings);
            let min = swarm
                .best_fitness
                .iter()
                .cloned()
                .fold(f64::INFINITY, f64::min);
            assert_eq!(swarm.best_fitness(), min);
            let x = swarm.best_position();
            assert_eq!(x[0] + x[1], swarm.best_evaluation().objective);
        }
    }

    #[test]
    fn a_ring_pulls_each_particle_towards_its_neighbourhoods_best() {
        let p = Sum {
            lo: vec![0.0],
            hi: vec![1.0],
        };
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut swarm = Swarm::new(&p.lo, &p.hi, vec![1.0], 7, None, &mut rng);
        swarm.best_fitness = vec![5.0, 3.0, 4.0, 3.0, 9.0, 1.0, f64::NAN];
        swarm.leader = 5;
        swarm.neighbourhood = 1;
        swarm.elect_social_attractors();
        // Particle 0 sees 6 (NaN), 0, 1; particle 2 sees the tie 1 = 3 and
        // keeps the first of its ring, 1.
        assert_eq!(swarm.attractors, vec![1, 1, 1, 3, 5, 5, 5]);
        swarm.neighbourhood = 2;
        swarm.elect_social_attractors();
        assert_eq!(swarm.attractors, vec![5, 1, 1, 5, 5, 5, 5]);
        for k in [0, 3, 10] {
            swarm.neighbourhood = k;
            swarm.elect_social_attractors();
            assert_eq!(swarm.attractors, vec![5; 7], "radius {k}");
        }
    }
}
