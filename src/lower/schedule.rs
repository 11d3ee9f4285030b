//! The force schedule: the ordered stages of one step, holding only what the scene needs.
//!
//! Each term has one inclusion rule (`rule_*`) reading the scene; a term the scene does not need is
//! simply absent, and so are the per-particle fields only it would use. The solver derives its loop
//! from this list, so a term that is not here costs nothing at run time.

use crate::geometry::Shape;
use crate::lang::scene::{DensityMethod, Explicit, Integrator, PressureMethod, Scene};
use crate::lang::source::Span;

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
    /// Pressure rate dp/dt of the evolved pressure (f64).
    PressureRate,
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
            Field::NumberDensity | Field::Density | Field::DensityRate | Field::Pressure | Field::PressureRate => 8,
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
            Field::PressureRate => "pressure_rate",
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
    /// The local mean pressure taken out of the pressure term, with the evolved pressure
    /// (Basa, Quinlan & Lastiwka 2009; Ramachandran & Puri 2019): see
    /// `physics::terms::pressure_gradient::mean_pressure`.
    MeanPressure,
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
            ForceTerm::MeanPressure => "mean_pressure",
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
    /// Open boundaries: buffer particles that crossed their face into the box become fluid (a
    /// copy starts a buffer depth further out), fluid that crossed out becomes buffer, buffer
    /// beyond the depth is removed; the mass through each face is counted.
    OpenBoundaries,
    /// Verlet neighbour lists (rebuilt, particles re-sorted by cell, once some particle moved half
    /// the skin).
    NeighbourSearch,
    /// `σ_i = Σ_j W_ij`, `ρ_i = m_i σ_i` (Hu & Adams 2006).
    DensitySummation,
    /// `dρ/dt = ρ Σ V_j v_ij · ∇W` (free surfaces).
    Continuity,
    /// Pressure from density, per phase.
    EquationOfState,
    /// The evolved pressure (`pressure edac`): `dp/dt = -ρ c² ∇·v + ν_e ∇²p`, `ν_e = α h c / 8`
    /// (Ramachandran & Puri 2019), at the new positions, integrated by the trapezoidal rule.
    PressureEvolution,
    /// The buffers' pressure and velocity: prescribed (a field or a profile), or the fluid's by a
    /// Shepard average of the neighbours in the box (zero gradient across the face).
    BufferValues,
    /// Adami (2012): wall pressure and no-slip velocity from the fluid neighbours, the velocity
    /// as Adami's reflection or extrapolated linearly to each wall particle's depth.
    WallExtrapolation(NoSlip),
    /// `∇C^{kl}` per pair of phases (or against empty space), then the interface stress Π; with
    /// `wetting`, the walls' tensions with the phases from their contact angles added to it.
    ColourGradient {
        /// Some wall has contact angles (`wall_adhesion`).
        wetting: bool,
    },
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
            Stage::OpenBoundaries => "open_boundaries",
            Stage::NeighbourSearch => "neighbour_search",
            Stage::DensitySummation => "density_summation",
            Stage::Continuity => "continuity",
            Stage::EquationOfState => "equation_of_state",
            Stage::PressureEvolution => "pressure_evolution",
            Stage::BufferValues => "buffer_values",
            Stage::WallExtrapolation(_) => "wall_extrapolation",
            Stage::ColourGradient { .. } => "colour_gradient",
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
            Stage::ColourGradient { wetting: true } => vec!["wall_adhesion"],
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
            Stage::PressureEvolution => vec![Field::Pressure, Field::PressureRate],
            Stage::WallExtrapolation(NoSlip::Adami) => vec![Field::WallVelocity],
            Stage::WallExtrapolation(NoSlip::Linear) => vec![Field::WallVelocity, Field::NoSlipScale],
            Stage::ColourGradient { .. } => vec![Field::ColourGradient],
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
            Stage::OpenBoundaries | Stage::BufferValues => Vec::new(),
        }
    }

    /// True for the stages that evaluate the state at fixed positions (everything but the kicks,
    /// the drift and the dissipative step, which change velocities): the initial evaluation at
    /// t = 0 runs these.
    pub fn evaluates(&self) -> bool {
        !matches!(self, Stage::KickDrift(_) | Stage::OpenBoundaries | Stage::Kick(_) | Stage::Dissipation(_))
    }

    /// The particle arrays a pass leaves wrong on a decomposed run's halo copies: those it
    /// computes from its neighbours (a halo copy's are partly outside the rank). They are
    /// refreshed from their owners after the pass, and nothing else: every other array of a halo
    /// copy is its owner's, because the passes that compute a particle from its own arrays alone
    /// (the kicks, the drift, the equation of state, the buffer transfers) run on halo copies too,
    /// on the same inputs. The buffers' values need no refresh: they are computed from what every
    /// rank gathers of the openings' first rows, the same on halo copies as on owners.
    pub fn halo_writes(&self) -> &'static [Array] {
        use Array::*;
        match self {
            Stage::DensitySummation => &[NumberDensity, Density, Pressure, Volume2, PressureVolume2],
            Stage::Continuity => &[NumberDensity, Density, DensityRate],
            Stage::PressureEvolution => &[Pressure, PressureRate, Volume2, PressureVolume2],
            Stage::WallExtrapolation(_) => {
                &[NumberDensity, Density, Pressure, Volume2, PressureVolume2, NoSlipScale, WallVelocity]
            }
            Stage::ColourGradient { .. } => &[InterfaceStress, Colour, SurfaceNormal],
            Stage::Curvature => &[SurfaceForce],
            // With the transport velocity's shift, which the force loop computes.
            Stage::Forces(_) => &[Acceleration, TransportShift],
            Stage::ViscousRenormalisation => &[ViscousRenormalisation],
            Stage::Dissipation(_) => &[Velocity],
            Stage::KickDrift(_)
            | Stage::OpenBoundaries
            | Stage::NeighbourSearch
            | Stage::EquationOfState
            | Stage::BufferValues
            | Stage::TransportVelocity
            | Stage::Kick(_) => &[],
        }
    }
}

/// The solver's per-particle arrays, by what they hold, for [`Stage::halo_writes`]. Those the
/// passes do not compute from neighbours (id, kind, group, phase, position, mass, viscosity) are
/// never refreshed.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Array {
    /// The velocity.
    Velocity,
    /// σ.
    NumberDensity,
    /// ρ.
    Density,
    /// p.
    Pressure,
    /// V².
    Volume2,
    /// (p - p_g) V².
    PressureVolume2,
    /// dρ/dt.
    DensityRate,
    /// dp/dt.
    PressureRate,
    /// The walls' linear no-slip scales.
    NoSlipScale,
    /// The acceleration.
    Acceleration,
    /// ṽ: the fluid's velocity the pair terms read, the walls' extrapolated no-slip velocity.
    WallVelocity,
    /// The colour gradients.
    Colour,
    /// The free-surface normal.
    SurfaceNormal,
    /// The free-surface curvature force.
    SurfaceForce,
    /// The transport velocity's shift.
    TransportShift,
    /// The interface stress Π V².
    InterfaceStress,
    /// The viscous renormalisation tensors.
    ViscousRenormalisation,
}

/// The ordered stages of one step.
#[derive(Clone, Debug, PartialEq)]
pub struct Schedule {
    /// In execution order.
    pub stages: Vec<Stage>,
    /// The long-run options, each as set or as its rule chose, with the reason.
    pub choices: Vec<Choice>,
}

/// A long-run option of the `run` block as the schedule holds it: set in the file, or chosen by
/// its rule (`sdpd lower` prints both, with the reason).
#[derive(Clone, Debug, PartialEq)]
pub struct Choice {
    /// The setting's name (`transport_velocity`).
    pub option: &'static str,
    /// On (`on`, `renormalised`, `linear`).
    pub on: bool,
    /// The words for off and on.
    pub words: [&'static str; 2],
    /// Set in the file (with where), rather than chosen by the rule.
    pub explicit: Option<Span>,
    /// What the rule found: the reason for its choice, or what it would have chosen.
    pub why: String,
    /// Where the file turns the option off against the rule: the expected consequence.
    pub against_rule: Option<String>,
}

impl Schedule {
    /// The schedule for a scene: one inclusion rule per term.
    pub fn for_scene(scene: &Scene, fluid_phases: &[bool]) -> Schedule {
        let open = !scene.openings.is_empty();
        let mut stages = vec![Stage::KickDrift(scene.run.integrator)];
        if open {
            stages.push(Stage::OpenBoundaries);
        }
        stages.push(Stage::NeighbourSearch);
        stages.push(match scene.run.density {
            DensityMethod::Summation => Stage::DensitySummation,
            DensityMethod::Continuity => Stage::Continuity,
        });
        let pressure = rule_pressure(scene);
        stages.push(if pressure.on { Stage::PressureEvolution } else { Stage::EquationOfState });
        let transport = rule_transport_velocity(scene, fluid_phases);
        let renormalised = rule_viscous_renormalisation(scene);
        let no_slip = rule_no_slip(scene, fluid_phases);
        if open {
            stages.push(Stage::BufferValues);
        }
        if rule_walls(scene) {
            stages.push(Stage::WallExtrapolation(if no_slip.on { NoSlip::Linear } else { NoSlip::Adami }));
        }
        let surface_tension = rule_surface_tension(scene, fluid_phases);
        let free_surface = rule_free_surface_tension(scene, fluid_phases);
        if surface_tension || free_surface {
            // Contact angles act where an interface between phases meets a wall.
            let wetting =
                surface_tension && rule_walls(scene) && scene.walls.iter().any(|w| !w.contact_angles.is_empty());
            stages.push(Stage::ColourGradient { wetting });
        }
        if free_surface {
            stages.push(Stage::Curvature);
        }
        let implicit = rule_implicit_dissipation(scene);
        let viscous =
            ForceTerm::Viscous(if renormalised.on { ViscousOperator::Renormalised } else { ViscousOperator::Standard });
        let mut terms = vec![ForceTerm::PressureGradient];
        if pressure.on {
            terms.push(ForceTerm::MeanPressure);
        }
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
        if renormalised.on {
            stages.push(Stage::ViscousRenormalisation);
        }
        stages.push(Stage::Forces(terms));
        if transport.on {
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
        let mut choices = vec![transport, renormalised];
        if rule_walls(scene) {
            choices.push(no_slip);
        }
        // Printed where the file sets it or the rule turns it on: elsewhere `equation_of_state` is the plain
        // default.
        if pressure.on || pressure.explicit.is_some() {
            choices.push(pressure);
        }
        Schedule { stages, choices }
    }

    /// True if a force term is scheduled (explicit or in the dissipative step).
    pub fn has_term(&self, t: ForceTerm) -> bool {
        self.stages.iter().any(|s| match s {
            Stage::Forces(ts) | Stage::Dissipation(DissipativeStep { terms: ts, .. }) => ts.contains(&t),
            _ => false,
        })
    }

    /// True where walls with contact angles act on the interfaces (`wall_adhesion`).
    pub fn wetting(&self) -> bool {
        self.stages.iter().any(|s| matches!(s, Stage::ColourGradient { wetting: true }))
    }

    /// True if an interface or free-surface tension is scheduled.
    pub fn has_surface_tension(&self) -> bool {
        self.has_term(ForceTerm::SurfaceTension) || self.has_term(ForceTerm::FreeSurfaceTension)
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
    (0..scene.phases.len()).any(|p| !scene.body_force_on(p).is_zero())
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

/// The drift the background pressure adds to a shear flow per unit of its ratio to the driving
/// stress (`p_b / S`): measured on the Mach 0.01 channel (docs/validation.md §9d, L/40, 4 s), 0.18%
/// at `p_b = 0`, 0.21%, 0.55% and 4.4% at ratios 0.31, 3.1 and 31: about 0.13% a unit.
pub const BACKGROUND_DRIFT_PER_RATIO: f64 = 0.0013;

/// The ratio `p_b / S` above which the transport velocity is chosen: where the drift it removes
/// would be about 0.01% (the channels' error floor is 0.02-0.1%).
pub const TRANSPORT_VELOCITY_RATIO: f64 = 0.1;

/// Where a file sets an option to `off` against its rule, the consequence to name.
fn decide(
    option: &'static str,
    words: [&'static str; 2],
    set: Option<Explicit>,
    rule: bool,
    why: String,
    off_costs: impl FnOnce() -> String,
) -> Choice {
    let on = set.map_or(rule, |e| e.on);
    let against_rule = (set.is_some_and(|e| !e.on) && rule).then(off_costs);
    Choice { option, on, words, explicit: set.map(|e| e.origin), why, against_rule }
}

impl Choice {
    /// The word for the value taken.
    pub fn value(&self) -> &'static str {
        self.words[usize::from(self.on)]
    }
}

/// The stress that drives the flow, Pa: the largest of the body force's `ρ g ℓ`, the viscous
/// `η U / ℓ` and the dynamic `ρ U²`, with `ℓ` the box's smallest extent across the flow (along the
/// axes that are not periodic, the walls' gap; all periodic, the smallest) and `U` the walls' and
/// the references' speeds.
pub fn driving_stress(scene: &Scene) -> f64 {
    let sp = &scene.space;
    let extent = |a: usize| sp.max[a] - sp.min[a];
    let across = (0..sp.dim).filter(|&a| !sp.periodic[a]).map(extent).fold(f64::INFINITY, f64::min);
    let ell = if across.is_finite() { across } else { (0..sp.dim).map(extent).fold(f64::INFINITY, f64::min) };
    let mut u: f64 = scene.walls.iter().map(|w| scene.wall_speed(w)).fold(0.0, f64::max).max(scene.inlet_speed());
    for r in &scene.references {
        u = u.max(r.kind.peak_speed().unwrap_or(0.0));
    }
    // An open boundary's pressure drop drives the flow as a body force would.
    let open = scene.open_pressure_drop();
    (0..scene.phases.len())
        .map(|p| {
            let ph = &scene.phases[p];
            let g = scene.peak(&scene.body_force_on(p));
            (ph.density * g * ell).max(ph.viscosity * u / ell).max(ph.density * u * u).max(open)
        })
        .fold(0.0, f64::max)
}

/// What puts a scene outside the family the transport-velocity and no-slip rules were measured on
/// (filled scenes without interface stress or thermal noise).
fn unmeasured(scene: &Scene, fluid_phases: &[bool]) -> Option<&'static str> {
    if scene.run.density == DensityMethod::Continuity {
        Some("a free surface")
    } else if rule_surface_tension(scene, fluid_phases) || rule_free_surface_tension(scene, fluid_phases) {
        Some("surface tension")
    } else if scene.thermal.is_some() {
        Some("thermal noise")
    } else {
        None
    }
}

/// The transport velocity (Adami, Hu & Adams 2013) where the background pressure is more than
/// [`TRANSPORT_VELOCITY_RATIO`] of the driving stress, in the scenes it was measured on: filled
/// (no free surface), without interface stress or thermal noise. Its measured effect there: the
/// Mach 0.01 channel 4.4% -> 0.18% at 3 s, the cylinder array at 1000 times the flow speed 3.2x
/// -> 1% of Sangani & Acrivos's flux, the seed channel's drift 0.21% -> 0.18%.
fn rule_transport_velocity(scene: &Scene, fluid_phases: &[bool]) -> Choice {
    let pb = scene.phases.iter().map(|p| p.eos.background_pressure).fold(0.0, f64::max);
    let stress = driving_stress(scene);
    let ratio = if stress > 0.0 { pb / stress } else { f64::INFINITY };
    let (rule, why) = match unmeasured(scene, fluid_phases) {
        Some(what) => (false, format!("not measured with {what}")),
        None if pb <= 0.0 => (false, "no background pressure".to_string()),
        None if stress == 0.0 => (false, "no driving stress to compare the background pressure with".to_string()),
        None => (
            ratio > TRANSPORT_VELOCITY_RATIO,
            format!(
                "background pressure {pb:.3e} Pa is {ratio:.3} x the driving stress {stress:.3e} Pa (rule: on above {TRANSPORT_VELOCITY_RATIO})"
            ),
        ),
    };
    decide("transport_velocity", ["off", "on"], scene.run.transport_velocity, rule, why, || {
        format!(
            "the background pressure, {ratio:.3} x the driving stress, makes sliding layers drift by about {:.2}% (0.13% a unit of the ratio, docs/validation.md §9d)",
            100.0 * BACKGROUND_DRIFT_PER_RATIO * ratio
        )
    })
}

/// The renormalised viscous operator stays opt-in: it costs 2-2.6x a plain step (a third pair loop),
/// and the drift it removes is small (the seed channel, with the other two options, 0.057-0.136% ->
/// 0.100-0.113% from 1 s to 12 s at L/40: a narrower band, not a smaller error).
fn rule_viscous_renormalisation(scene: &Scene) -> Choice {
    decide(
        "viscous_operator",
        ["standard", "renormalised"],
        scene.run.renormalised_viscosity,
        false,
        "opt-in: 2-2.6x a step for a narrower long-run band (docs/validation.md §9d)".to_string(),
        String::new,
    )
}

/// The linear no-slip extrapolation where every wall is flat (a half-space or a box), in filled
/// scenes without interface stress or thermal noise (where it was measured): Couette 0.0113% ->
/// 0.0068%, two-layer Poiseuille 0.194% -> 0.149%, the seed channel 0.101-0.182% -> 0.057-0.136%.
/// Not on curved walls: round a cylinder of five spacings' radius it left a small reverse flow.
/// The evolved pressure, as the file sets it or by [`Scene::pressure_rule`].
fn rule_pressure(scene: &Scene) -> Choice {
    let (rule, why) = scene.pressure_rule();
    let set =
        scene.run.pressure_origin.map(|origin| Explicit { on: scene.run.pressure == PressureMethod::Edac, origin });
    decide("pressure", ["equation_of_state", "edac"], set, rule, why, || {
        "the summation density follows the lattice rows sliding past the turning wall (circular Couette: 26-35% of the rim speed off, against 1.6% with edac)".to_string()
    })
}

fn rule_no_slip(scene: &Scene, fluid_phases: &[bool]) -> Choice {
    let flat = scene.walls.iter().all(|w| matches!(w.shape, Shape::HalfSpace { .. } | Shape::Box { .. }));
    let (rule, why) = if let Some(what) = unmeasured(scene, fluid_phases) {
        (false, format!("not measured with {what}"))
    } else if !flat {
        (false, "a curved wall (rule: linear where every wall is flat)".to_string())
    } else {
        (true, "every wall is flat (rule: linear where every wall is flat)".to_string())
    };
    decide("no_slip", ["adami", "linear"], scene.run.linear_no_slip, rule, why, || {
        "Adami's reflection leaves the walls' slip (Couette 0.0113% against 0.0068%, two-layer Poiseuille 0.194% against 0.149%)".to_string()
    })
}

/// Noise only with `thermal`.
fn rule_thermal_noise(scene: &Scene) -> bool {
    scene.thermal.is_some()
}
