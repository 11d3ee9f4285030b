//! The force schedule: the ordered stages of one step, holding only what the scene needs.
//!
//! Each term has one inclusion rule (`rule_*`) reading the scene; a term the scene does not need is
//! simply absent, and so are the per-particle fields only it would use. The solver derives its loop
//! from this list, so a term that is not here costs nothing at run time.

use crate::lang::scene::{DensityMethod, Integrator, Scene};

/// A per-particle field a stage needs, with its size.
#[derive(Copy, Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Field {
    /// Acceleration (d f64).
    Acceleration,
    /// Half-step velocity of the Verlet integrator (d f64).
    HalfVelocity,
    /// Number density σ (f64).
    NumberDensity,
    /// Mass density ρ (f64).
    Density,
    /// Density rate dρ/dt (f64).
    DensityRate,
    /// Pressure p (f64).
    Pressure,
    /// Extrapolated wall velocity ṽ (d f64).
    WallVelocity,
    /// Total colour gradient towards the other phases (d f64): the interface normal.
    ColourGradient,
    /// Interface stress Π V² (d×d f64), also packed for the pair loop.
    InterfaceStress,
    /// Free-surface curvature force per unit mass (d f64).
    SurfaceForce,
    /// Cell index and sort permutation for the neighbour search (2 u32).
    CellIndex,
    /// Verlet neighbour rows (a slot per neighbour), and the positions at the last build.
    NeighbourList,
    /// Pair friction γ of the implicit dissipative step (f64 per pair), and each particle's row of
    /// partners and frictions.
    PairFriction,
    /// The conjugate-gradient vectors of the implicit dissipative step (4 × d f64).
    SolverVectors,
    /// The background-pressure acceleration of the transport velocity (d f64).
    TransportShift,
    /// BiCGSTAB's further vectors, with the walls inside the implicit system (4 × d f64).
    BicgstabVectors,
    /// Each particle's viscous renormalisation tensor (d×d f64), also packed for the pair loop.
    ViscousRenormalisation,
    /// Each wall particle's linear no-slip scale `β`, and its depth and surface normal (f64, d f64).
    NoSlipScale,
}

impl Field {
    /// Bytes per particle in dimension `dim` with about `neighbours` list entries per particle.
    pub fn bytes(self, dim: usize, neighbours: usize) -> usize {
        match self {
            // One u32 slot per neighbour (rows of both halves of every pair); per particle the
            // row's offset, upper-half and outside-block starts (3 u32), the positions at the
            // last build, the wall flag and the cell key of the build.
            Field::NeighbourList => 4 * neighbours + 12 + 8 * dim + 1 + 4,
            Field::Acceleration | Field::HalfVelocity | Field::WallVelocity => 8 * dim,
            Field::NumberDensity | Field::Density | Field::DensityRate | Field::Pressure => 8,
            Field::ColourGradient => 8 * dim,
            Field::InterfaceStress => 8 * dim * dim,
            Field::SurfaceForce => 8 * dim,
            Field::CellIndex => 8,
            // γ and W per list entry; per particle the diagonal and the step's summed impulse.
            Field::PairFriction => 16 * neighbours + 8 + 8 * dim,
            // r, z, p, q, and the walls' extrapolation sums.
            Field::SolverVectors => 32 * dim + 8 + 8 * dim,
            Field::TransportShift => 8 * dim,
            Field::BicgstabVectors => 32 * dim,
            // The tensor, and the fourth moment it is solved from (6 entries in 2D, 21 in 3D).
            Field::ViscousRenormalisation => 8 * dim * dim + if dim == 2 { 48 } else { 168 },
            Field::NoSlipScale => 16 + 8 * dim,
        }
    }

    /// Name in the summary.
    pub fn name(self) -> &'static str {
        match self {
            Field::Acceleration => "acceleration",
            Field::HalfVelocity => "half_velocity",
            Field::NumberDensity => "number_density",
            Field::Density => "density",
            Field::DensityRate => "density_rate",
            Field::Pressure => "pressure",
            Field::WallVelocity => "wall_velocity",
            Field::ColourGradient => "colour_gradient",
            Field::InterfaceStress => "interface_stress",
            Field::SurfaceForce => "surface_force",
            Field::CellIndex => "cell_index",
            Field::NeighbourList => "neighbour_list",
            Field::PairFriction => "pair_friction",
            Field::SolverVectors => "solver_vectors",
            Field::TransportShift => "transport_shift",
            Field::BicgstabVectors => "bicgstab_vectors",
            Field::ViscousRenormalisation => "viscous_renormalisation",
            Field::NoSlipScale => "no_slip_scale",
        }
    }
}

/// How a wall particle's no-slip velocity follows the fluid's.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum NoSlip {
    /// `ṽ_w = 2 v_wall - Σ W v_f / Σ W` (Adami, Hu & Adams 2012).
    Adami,
    /// `ṽ_w = v_wall - β (Σ W v_f / Σ W - v_wall)`, `β` the wall particle's depth over the fluid's
    /// mean distance from the surface: the fluid's velocity extrapolated linearly.
    Linear,
}

/// Which viscous operator the viscous term uses.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum ViscousOperator {
    /// Hu & Adams (2006): `η̄ (V_i² + V_j²) (W'/r) v_ij`.
    Standard,
    /// The pair weights scaled by each particle's renormalisation tensor, exact for quadratic
    /// velocity fields (`viscous::RenormalisedViscous`).
    Renormalised,
}

/// The force terms of the momentum equation (physics.md), one file each in the solver.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum ForceTerm {
    /// `-(1/m_i) Σ (p_i V_i² + p_j V_j²) W' e_ij` (Hu & Adams 2006).
    PressureGradient,
    /// `(1/m_i) Σ η̄ (V_i² + V_j²) (W'/r) v_ij` (Hu & Adams 2006), with its operator.
    Viscous(ViscousOperator),
    /// `(1/m_i) Σ (Π_i V_i² + Π_j V_j²) · W' e_ij` (CSF in stress form, Hu & Adams 2006).
    SurfaceTension,
    /// `-α κ n / ρ` on a free surface (CSF in force form, Brackbill et al. 1992, Morris 2000).
    FreeSurfaceTension,
    /// Constant acceleration g (scene and per phase).
    BodyForce,
    /// SDPD random pair forces (Español & Revenga 2003), counter-based stream.
    ThermalNoise,
}

impl ForceTerm {
    /// The name the solver's execution trace gives the term (the operator's, for the viscous term).
    pub fn trace_name(self) -> &'static str {
        match self {
            ForceTerm::Viscous(ViscousOperator::Renormalised) => "viscous_renormalised",
            t => t.name(),
        }
    }

    /// Name in the summary.
    pub fn name(self) -> &'static str {
        match self {
            ForceTerm::PressureGradient => "pressure_gradient",
            ForceTerm::Viscous(_) => "viscous",
            ForceTerm::SurfaceTension => "surface_tension",
            ForceTerm::FreeSurfaceTension => "free_surface_tension",
            ForceTerm::BodyForce => "body_force",
            ForceTerm::ThermalNoise => "thermal_noise",
        }
    }
}

/// One pass of a step. The solver executes exactly this list, in this order, and `sdpd lower`
/// prints it.
#[derive(Clone, Debug, PartialEq)]
pub enum Stage {
    /// First half kick of the fluid, drift of every particle (walls with their velocity), periodic
    /// wrap.
    KickDrift(Integrator),
    /// Verlet neighbour lists (rebuilt, particles re-sorted by cell, once some particle moved half
    /// the skin).
    NeighbourSearch,
    /// `σ_i = Σ_j W_ij`, `ρ_i = m_i σ_i` (Hu & Adams 2006).
    DensitySummation,
    /// `dρ/dt = ρ Σ V_j v_ij · ∇W` (free surfaces).
    Continuity,
    /// Pressure from density, per phase.
    EquationOfState,
    /// Adami (2012): wall pressure and no-slip velocity from the fluid neighbours, the velocity
    /// as Adami's reflection or extrapolated linearly to each wall particle's depth.
    WallExtrapolation(NoSlip),
    /// `∇C^{kl}` per pair of phases (or against empty space), then the interface stress Π.
    ColourGradient,
    /// Free surfaces: unit normals, curvature `κ = ∇·n̂` and the CSF force `-α κ n / ρ`.
    Curvature,
    /// Each particle's viscous renormalisation tensor `A_i` from the fourth moment of its
    /// neighbours, so that the viscous operator is exact for quadratic velocity fields.
    ViscousRenormalisation,
    /// The fused pair loop over the force terms listed, gathered per particle.
    Forces(Vec<ForceTerm>),
    /// Transport velocity (Adami, Hu & Adams 2013): `-(p_b/m_i) Σ (V_i² + V_j²) W' e_ij`, the
    /// background pressure's push, which moves the particles (the drift uses `v + a_b dt/2`)
    /// instead of entering the momentum equation (whose pressure term then reads `p - p_b`).
    TransportVelocity,
    /// Second half kick of the fluid.
    Kick(Integrator),
    /// The dissipative pair terms listed (viscous friction, and the random pair forces with
    /// `thermal`) over the whole step, implicit: Crank-Nicolson in the velocities, solved by
    /// conjugate gradients. It keeps the Maxwell-Boltzmann distribution exactly for any step.
    Dissipation(DissipativeStep),
}

/// The implicit dissipative step's payload: its terms, how it integrates and solves, and the
/// heat bath its random forces draw from.
#[derive(Clone, Debug, PartialEq)]
pub struct DissipativeStep {
    /// The viscous friction, and [`ForceTerm::ThermalNoise`] exactly where `bath` is set.
    pub terms: Vec<ForceTerm>,
    /// Integration and solver.
    pub method: ImplicitMethod,
    /// Temperature and stream of the random pair forces.
    pub bath: Option<Bath>,
}

/// The heat bath of the random pair forces.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Bath {
    /// Temperature, K.
    pub temperature: f64,
    /// Seed of the counter-based noise stream.
    pub seed: u64,
}

impl Stage {
    /// Name in the summary.
    pub fn name(&self) -> &'static str {
        match self {
            Stage::KickDrift(_) => "kick_drift",
            Stage::NeighbourSearch => "neighbour_search",
            Stage::DensitySummation => "density_summation",
            Stage::Continuity => "continuity",
            Stage::EquationOfState => "equation_of_state",
            Stage::WallExtrapolation(_) => "wall_extrapolation",
            Stage::ColourGradient => "colour_gradient",
            Stage::Curvature => "curvature",
            Stage::Forces(_) => "forces",
            Stage::TransportVelocity => "transport_velocity",
            Stage::ViscousRenormalisation => "viscous_tensor",
            Stage::Kick(_) => "kick",
            Stage::Dissipation(_) => "dissipation",
        }
    }

    /// What the solver's execution trace must show for this stage: its name and the names of
    /// the terms (or the no-slip rule) it evaluates.
    pub fn expected_trace(&self) -> (&'static str, Vec<&'static str>) {
        let terms = match self {
            Stage::Forces(ts) | Stage::Dissipation(DissipativeStep { terms: ts, .. }) => {
                ts.iter().map(|t| t.trace_name()).collect()
            }
            Stage::WallExtrapolation(NoSlip::Adami) => vec!["no_slip_adami"],
            Stage::WallExtrapolation(NoSlip::Linear) => vec!["no_slip_linear"],
            _ => Vec::new(),
        };
        (self.name(), terms)
    }

    /// The fields this stage writes or reads beyond the core arrays.
    pub fn fields(&self) -> Vec<Field> {
        match self {
            Stage::NeighbourSearch => vec![Field::CellIndex, Field::NeighbourList],
            Stage::DensitySummation => vec![Field::NumberDensity, Field::Density],
            Stage::Continuity => vec![Field::Density, Field::DensityRate],
            Stage::EquationOfState => vec![Field::Pressure],
            Stage::WallExtrapolation(NoSlip::Adami) => vec![Field::WallVelocity],
            Stage::WallExtrapolation(NoSlip::Linear) => vec![Field::WallVelocity, Field::NoSlipScale],
            Stage::ColourGradient => vec![Field::ColourGradient],
            Stage::Curvature => vec![Field::SurfaceForce],
            Stage::Forces(terms) => {
                let mut f = vec![Field::Acceleration];
                if terms.contains(&ForceTerm::SurfaceTension) {
                    f.push(Field::InterfaceStress);
                }
                f
            }
            Stage::KickDrift(_) | Stage::Kick(_) => vec![Field::HalfVelocity],
            Stage::Dissipation(_) => vec![Field::PairFriction, Field::SolverVectors],
            Stage::TransportVelocity => vec![Field::TransportShift],
            Stage::ViscousRenormalisation => vec![Field::ViscousRenormalisation],
        }
    }

    /// True for the stages that evaluate the state at fixed positions (everything but the kicks,
    /// the drift and the dissipative step, which change velocities): the initial evaluation at
    /// t = 0 runs these.
    pub fn evaluates(&self) -> bool {
        !matches!(self, Stage::KickDrift(_) | Stage::Kick(_) | Stage::Dissipation(_))
    }
}

/// The ordered stages of one step.
#[derive(Clone, Debug, PartialEq)]
pub struct Schedule {
    /// In execution order.
    pub stages: Vec<Stage>,
}

impl Schedule {
    /// The schedule for a scene: one inclusion rule per term.
    pub fn for_scene(scene: &Scene, fluid_phases: &[bool]) -> Schedule {
        let mut stages = vec![Stage::KickDrift(scene.run.integrator), Stage::NeighbourSearch];
        stages.push(match scene.run.density {
            DensityMethod::Summation => Stage::DensitySummation,
            DensityMethod::Continuity => Stage::Continuity,
        });
        stages.push(Stage::EquationOfState);
        if rule_walls(scene) {
            stages.push(Stage::WallExtrapolation(if scene.run.linear_no_slip {
                NoSlip::Linear
            } else {
                NoSlip::Adami
            }));
        }
        let surface_tension = rule_surface_tension(scene, fluid_phases);
        let free_surface = rule_free_surface_tension(scene, fluid_phases);
        if surface_tension || free_surface {
            stages.push(Stage::ColourGradient);
        }
        if free_surface {
            stages.push(Stage::Curvature);
        }
        let implicit = rule_implicit_dissipation(scene);
        let viscous = ForceTerm::Viscous(if rule_viscous_renormalisation(scene) {
            ViscousOperator::Renormalised
        } else {
            ViscousOperator::Standard
        });
        let mut terms = vec![ForceTerm::PressureGradient];
        if !implicit {
            terms.push(viscous);
        }
        if surface_tension {
            terms.push(ForceTerm::SurfaceTension);
        }
        if free_surface {
            terms.push(ForceTerm::FreeSurfaceTension);
        }
        if rule_body_force(scene) {
            terms.push(ForceTerm::BodyForce);
        }
        if rule_viscous_renormalisation(scene) {
            stages.push(Stage::ViscousRenormalisation);
        }
        stages.push(Stage::Forces(terms));
        if rule_transport_velocity(scene) {
            stages.push(Stage::TransportVelocity);
        }
        stages.push(Stage::Kick(scene.run.integrator));
        if implicit {
            let mut terms = vec![viscous];
            let bath = scene.thermal.as_ref().filter(|_| rule_thermal_noise(scene)).map(|t| {
                terms.push(ForceTerm::ThermalNoise);
                Bath { temperature: t.temperature, seed: t.seed }
            });
            let method = ImplicitMethod::new(scene.run.integrator, bath.is_some());
            stages.push(Stage::Dissipation(DissipativeStep { terms, method, bath }));
        }
        Schedule { stages }
    }

    /// True if a force term is scheduled (explicit or in the dissipative step).
    pub fn has_term(&self, t: ForceTerm) -> bool {
        self.stages.iter().any(|s| match s {
            Stage::Forces(ts) | Stage::Dissipation(DissipativeStep { terms: ts, .. }) => ts.contains(&t),
            _ => false,
        })
    }

    /// True when the viscous term is integrated implicitly (its stability limit does not apply).
    pub fn implicit_dissipation(&self) -> bool {
        self.dissipative_step().is_some()
    }

    /// The implicit dissipative step, where one is scheduled.
    pub fn dissipative_step(&self) -> Option<&DissipativeStep> {
        self.stages.iter().find_map(|s| match s {
            Stage::Dissipation(d) => Some(d),
            _ => None,
        })
    }

    /// True if a stage of this kind is scheduled.
    pub fn has(&self, name: &str) -> bool {
        self.stages.iter().any(|s| s.name() == name)
    }

    /// The per-particle fields the schedule needs, sorted and without repeats.
    pub fn fields(&self) -> Vec<Field> {
        let mut f: Vec<Field> = self.stages.iter().flat_map(|s| s.fields()).collect();
        if self.implicit_dissipation() && self.stages.contains(&Stage::KickDrift(Integrator::Splitting)) {
            f.push(Field::BicgstabVectors);
        }
        f.sort();
        f.dedup();
        f
    }
}

/// Walls need the extrapolation stage.
fn rule_walls(scene: &Scene) -> bool {
    !scene.walls.is_empty()
}

/// Interface stress needs a non-zero coefficient between two filled phases.
fn rule_surface_tension(scene: &Scene, fluid_phases: &[bool]) -> bool {
    let filled = |p: usize| fluid_phases.get(p).copied().unwrap_or(false);
    scene.surface_tension.iter().any(|st| st.alpha > 0.0 && filled(st.a) && st.b.is_some_and(filled))
}

/// The free-surface force needs a non-zero coefficient between a filled phase and empty space.
fn rule_free_surface_tension(scene: &Scene, fluid_phases: &[bool]) -> bool {
    let filled = |p: usize| fluid_phases.get(p).copied().unwrap_or(false);
    scene.surface_tension.iter().any(|st| st.alpha > 0.0 && filled(st.a) && st.b.is_none())
}

/// A body force term only where some phase feels a non-zero force.
fn rule_body_force(scene: &Scene) -> bool {
    (0..scene.phases.len()).any(|p| scene.body_force_on(p) != glam::DVec3::ZERO)
}

/// The dissipative terms move to the implicit step with noise: an explicit friction beside the
/// noise heats or cools the fluid by a fraction of order `γ dt / m` (LAMMPS's SDPD style is 18%
/// cold at the viscous limit), the Crank-Nicolson step keeps `T` exact at any step.
/// The splitting integrator moves them there in any scene: implicit, the viscous step is stable
/// at any `dt`.
pub fn rule_implicit_dissipation(scene: &Scene) -> bool {
    scene.thermal.is_some() || scene.run.integrator == Integrator::Splitting
}

/// How the implicit dissipative step integrates and solves.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct ImplicitMethod {
    /// θ of `(M + θ dt L) v⁺ = (M - (1 - θ) dt L) v + ξ`.
    pub theta: f64,
    /// The walls' no-slip velocity inside the system (BiCGSTAB: not symmetric) rather than a bath
    /// fixed at the start of the step (conjugate gradients).
    pub walls_inside: bool,
}

impl ImplicitMethod {
    /// With noise, Crank-Nicolson: it keeps the temperature exact at any step. Without, backward
    /// Euler: Crank-Nicolson leaves the stiff modes ringing at a large step (measured: Poiseuille
    /// stuck at 10.7% at the acoustic step, 0.12% with backward Euler). The splitting integrator
    /// puts the walls inside the system, which is what lets it pass the viscous limit.
    pub fn new(integrator: Integrator, thermal: bool) -> Self {
        ImplicitMethod { theta: if thermal { 0.5 } else { 1.0 }, walls_inside: integrator == Integrator::Splitting }
    }

    /// For the summary.
    pub fn describe(&self) -> String {
        let scheme = if self.theta == 0.5 { "Crank-Nicolson" } else { "backward Euler" };
        if self.walls_inside {
            format!("{scheme}, BiCGSTAB with the walls' no-slip velocity inside")
        } else {
            format!("{scheme}, conjugate gradients")
        }
    }
}

/// The transport velocity where the run asks for it.
fn rule_transport_velocity(scene: &Scene) -> bool {
    scene.run.transport_velocity
}

/// The renormalised viscous operator where the run asks for it.
fn rule_viscous_renormalisation(scene: &Scene) -> bool {
    scene.run.renormalised_viscosity
}

/// Noise only with `thermal`.
fn rule_thermal_noise(scene: &Scene) -> bool {
    scene.thermal.is_some()
}
