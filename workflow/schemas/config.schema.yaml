$schema: "https://json-schema.org/draft/2020-12/schema"
title: demtriax study configuration
description: >
  One study = one config file. SI units throughout: Pa, m, s, kg/m3.
  Every optional field has its default here (the one place defaults live):
  demtriax.plan.study.load_config fills them in, then validates the result and
  makes the semantic checks a schema cannot express (PSD shape, cell size
  against d_max, ...).
type: object
additionalProperties: false
required: [study, seed, material, sample, preparation, shear, runs]
properties:
  study:
    type: string
    pattern: "^[A-Za-z0-9_.-]+$"
    description: name of the study; outputs go to results/<study>/ and reports/<study>/
  seed:
    type: integer
    minimum: 1
    description: random seed of the sample (placement and size draw)
  lammps:
    type: object
    additionalProperties: false
    default: {}
    properties:
      executable:
        type: [string, "null"]
        default: null
        description: LAMMPS executable; null = lmp of the project's virtual environment
      prefix:
        type: [string, "null"]
        default: null
        description: install prefix of your own LAMMPS build to compile the plugin against; null = the PyPI wheel
      ranks:
        type: integer
        minimum: 1
        default: 1
        description: MPI ranks per LAMMPS run
      threads:
        type: integer
        minimum: 1
        default: 1
        description: >
          OpenMP threads per rank in the pair style's force loop (a run uses ranks x threads
          cores; the rest of LAMMPS's step stays on one thread per rank). The digits of a
          run depend on ranks and threads, its statistics do not.
      neighbor:
        enum: [bin, multi]
        default: bin
        description: neighbour-list style; multi pays off for wide size ranges
      skin_fraction:
        type: number
        exclusiveMinimum: 0
        maximum: 1
        default: 0.3
        description: neighbour skin as a fraction of d_min
  material:
    type: object
    additionalProperties: false
    required: [density, poisson_ratio, friction_prep, friction_shear, local_damping]
    properties:
      density: {type: number, exclusiveMinimum: 0, maximum: 30000, description: "particle density [kg/m3]"}
      poisson_ratio: {type: number, minimum: 0, exclusiveMaximum: 0.5, description: "Poisson's ratio nu of the particles [-]"}
      friction_prep: {type: number, minimum: 0, maximum: 2, description: "mu during isotropic preparation"}
      friction_shear: {type: number, minimum: 0, maximum: 2, description: "mu during shearing"}
      local_damping: {type: number, minimum: 0, exclusiveMaximum: 1, description: "Cundall local damping coefficient"}
      rolling:
        type: object
        additionalProperties: false
        default: {}
        description: >
          Rolling resistance while shearing (physics.md section 10; never in the preparation):
          a spring, a dashpot and a slider on the relative rolling displacement of each
          contact, with the kinematics of stock LAMMPS pair granular rolling sds. The torque
          is R* n x F_r, R* = R_i R_j/(R_i + R_j), so the rolling moment is at most
          friction x R* x F_n. Off by default (friction 0, the paper's freely rotating
          spheres). A set of runs can sweep it (runs.<set>.rolling_frictions).
        properties:
          friction: {type: number, minimum: 0, maximum: 2, default: 0.0, description: "rolling friction mu_roll [-]: |F_r| <= mu_roll F_n, the moment at most mu_roll R* F_n; 0 = no rolling resistance"}
          stiffness: {type: number, exclusiveMinimum: 0, default: 1.0, description: "rolling spring stiffness: a multiple of the contact's tangential stiffness k_t [-] (stiffness_of: tangential; the rolling moment stiffness is then stiffness x k_t R*^2) or in N/m (stiffness_of: absolute)"}
          stiffness_of: {enum: [tangential, absolute], default: tangential, description: "tangential: k_roll = stiffness x k_t, following the overlap and the contact law, updated incrementally as the tangential force; absolute: k_roll = stiffness [N/m] for every contact, as stock rolling sds"}
          damping: {type: number, minimum: 0, default: 0.0, description: "rolling dashpot gamma_roll [N s/m], in F_r = F_spring - gamma_roll v_roll; 0 = none (as the contact law has no dashpots)"}
  sample:
    type: object
    additionalProperties: false
    properties:
      psd_mm:
        type: [array, "null"]
        default: null
        minItems: 2
        items:
          type: array
          minItems: 2
          maxItems: 2
          items: {type: number}
        description: "(diameter [mm], percent passing by mass) points, log-linear between them; give it, psd_csv or data_file"
      psd_csv:
        type: [string, "null"]
        default: null
        description: "a sieve curve as a CSV file (header diameter_mm,percent_passing; a row per sieve; path relative to the working directory), read into psd_mm when the config is loaded (demtriax.plan.inputs)"
      data_file:
        type: [string, "null"]
        default: null
        description: "your own sample: a LAMMPS data file for atom_style sphere (id type diameter density x y z, SI units) in a cubic box, periodic; it replaces the generated loose packing (replicates 1; its grading and count become psd_mm and n_particles; no n_particles, cell_size, loose_solid_fraction or size_range_mm then)"
      data_file_max_overlap: {type: number, minimum: 0, maximum: 1, default: 0.05, description: "the largest overlap of two spheres of data_file, as a fraction of the smaller radius (periodic images included), that it may have"}
      size_range_mm:
        type: [array, "null"]
        default: null
        minItems: 2
        maxItems: 2
        items: {type: number, exclusiveMinimum: 0}
        description: "truncate the PSD to [d_lo, d_hi] mm for a reduced-scale scene"
      n_particles: {type: [integer, "null"], minimum: 10, default: null, description: "number of particles (give it or cell_size)"}
      cell_size: {type: [number, "null"], exclusiveMinimum: 0, default: null, description: "dense cell side [m] (instead of n_particles)"}
      loose_solid_fraction: {type: [number, "null"], exclusiveMinimum: 0, maximum: 0.45, default: null, description: "solid fraction of the generated loose packing (required unless data_file; with data_file the file's)"}
      replicates: {type: integer, minimum: 1, maximum: 1000, default: 1, description: "replicate samples K: every run once per replicate, replicate k placed with seed + k"}
  preparation:
    type: object
    additionalProperties: false
    required: [confining_stress, shear_modulus]
    properties:
      confining_stress: {type: number, exclusiveMinimum: 0, maximum: 1.0e9, quantity: stress, description: "sigma'_0 [Pa]: every preparation compresses its loose packing to it"}
      shear_modulus: {type: number, exclusiveMinimum: 0, maximum: 1.0e12, quantity: modulus, description: "G of the drained and constant-p' runs where their sections give none, and of the critical-state reference line [Pa]"}
      timestep_fraction: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.5, description: "f in dt = f dt_Rayleigh while compressing (low stress, small overlaps: the stability benchmark's margin)"}
      max_rate: {type: number, exclusiveMinimum: 0, default: 500.0, description: "servo strain-rate cap [1/s]"}
      gain: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.2, description: "servo gain alpha: fraction of the stress error removed per step"}
      tolerance: {type: number, exclusiveMinimum: 0, maximum: 0.2, default: 0.005, description: "relative stress error to accept"}
      stationary_rate: {type: [number, "null"], exclusiveMinimum: 0, default: null, description: "the axial rate [1/s] the stationarity criteria are scaled by (the kinetic energy of its affine velocity between neighbours, the creep over final_strain at it); null: the shear's rate where it starts (strain_rate, or the rate that holds shear.inertial_number there). A number makes the preparations independent of the shear's rate settings (benchmarks that pair runs at several rates on the same start states)"}
      ke_tolerance: {type: number, exclusiveMinimum: 0, default: 0.01, description: "stationary: kinetic energy (of the particles ke_of names) below this times (1/2) M (strain_rate d50)^2, the kinetic energy of the shear's affine velocity between neighbours (M the whole sample's mass)"}
      ke_of: {enum: [network, all], default: network, description: "the particles whose kinetic energy the stationarity test counts: network, those with two or more contacts (the rattlers left out, as in Z_m: they carry no stress, and in a static packing of the paper's grading they hold almost all of it); all, every particle"}
      creep_tolerance: {type: number, exclusiveMinimum: 0, default: 1.0e-4, description: "stationary: the creep of the void ratio, |de/dt| over the creep window, would move e by less than this over the whole shear (final_strain / strain_rate)"}
      creep_checks: {type: integer, minimum: 1, default: 5, description: "the creep window, in checks (check_every steps each)"}
      check_every: {type: integer, minimum: 1, default: 2000, description: "time steps between the checks of stationarity"}
      max_steps: {type: integer, minimum: 1, default: 2000000, description: "step budget of a compression (of each of its stages); beyond it the stage fails"}
      preload_ratio:
        oneOf: [{type: number, minimum: 1, maximum: 1000}, {const: auto}]
        default: auto
        description: >
          the preparation first compresses the loose packing to k x confining_stress and makes
          it stationary there (the same criteria), then unloads it to confining_stress and
          makes it stationary again: an overconsolidation of the frictionless packing, whose
          creep toward a static state runs faster at the higher stress (docs/physics.md,
          Preparation; reports/bench-prep/). A number k >= 1 (1 = compression to
          confining_stress alone), or auto: k = max(1, 4.14e-5 E*/confining_stress), E* =
          G/(1-nu), i.e. k = 10 at 29 GPa and 150 kPa and no preload at 1.46 GPa
          (demtriax/physics/preparation.py). The drained and constant-p' runs' own consolidations have
          no preload
  shear:
    type: object
    additionalProperties: false
    required: [strain_rate, final_strain]
    properties:
      strain_rate: {type: number, exclusiveMinimum: 0, description: "axial compressive strain rate [1/s]; with inertial_number, the lowest rate the run may take"}
      inertial_number: {type: [number, "null"], exclusiveMinimum: 0, exclusiveMaximum: 0.1, default: null, description: "null: the fixed rate strain_rate; a number I: the axial rate holds I = rate d50 sqrt(rho/p') (physics.md section 7), updated every stiffness estimate of fix triax, between strain_rate and max_strain_rate"}
      max_strain_rate: {type: [number, "null"], exclusiveMinimum: 0, default: null, description: "with inertial_number: the highest axial rate [1/s]; null = 100 x strain_rate"}
      rate_change: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.02, description: "with inertial_number: the largest relative change of the rate per update (every 20 steps), so that it follows p' smoothly"}
      timestep: {enum: [rayleigh, stiffness], default: rayleigh, description: "rayleigh: dt = timestep_fraction x dt_Rayleigh of the smallest particle, fixed; stiffness: dt = timestep_safety x min over particles of sqrt(m/K) from the current contact stiffness (physics.md section 7, step_law.h), every 20 steps, never above timestep_max_fraction x dt_Rayleigh"}
      timestep_safety: {type: number, exclusiveMinimum: 0, maximum: 2, default: 1.0, description: "timestep stiffness: the safety factor on min sqrt(m/K) (2 is the stability limit of one mass on one spring)"}
      timestep_max_fraction: {type: number, exclusiveMinimum: 0, maximum: 2, default: 1.0, description: "timestep stiffness: the step never exceeds this x dt_Rayleigh of the smallest particle"}
      timestep_growth: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.01, description: "timestep stiffness: the largest relative rise of the step per update (a smaller step applies at once); it starts from timestep_fraction x dt_Rayleigh"}
      final_strain: {type: number, exclusiveMinimum: 0, maximum: 0.5, quantity: strain, description: "axial strain at which a run ends [-, a fraction: 0.25 = 25 %]"}
      timestep_fraction: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.2, description: "f in dt = f dt_Rayleigh"}
      gain: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.2, description: "lateral servo gain alpha"}
      max_rate: {type: [number, "null"], exclusiveMinimum: 0, default: null, description: "cap on the lateral servo's strain rate [1/s]; null = 10 x the highest axial rate (strain_rate, or max_strain_rate with inertial_number)"}
      overlap_limit: {type: number, exclusiveMinimum: 0, maximum: 1, default: 1.0, description: "a shear run fails when any contact's overlap exceeds this fraction of the smaller radius, checked every 20 steps. An unstable time step overlaps by 125-345 % at the first check that sees it (the stability benchmark); a fine pinched between large particles reaches 30-60 % quasi-statically: 30 % at 46 MPa with G = 29 GPa and 60 % at 5.3 MPa with G = 1.46 GPa at the paper's grading (configs/validation.yaml), 30 % at 5.5 MPa with G = 1.46 GPa in the smoke scene (docs/performance.md). A lower limit stops such runs; the fix's message gives the kinetic energy, high for an unstable step, small for a pinched fine"}
      output_strain: {type: number, exclusiveMinimum: 0, quantity: strain, default: 0.0025, description: "axial strain between outputs"}
      small_strain_from: {type: [number, "null"], exclusiveMinimum: 0, quantity: strain, default: 1.0e-5, description: "the first of the log-spaced outputs below the first regular one (output_strain), small_strain_per_decade per decade of axial strain, so that the secant shear modulus is resolved from small strain (Fig. 9; the paper's first point is at 1e-5); null = regular outputs only"}
      small_strain_per_decade: {type: integer, minimum: 1, maximum: 20, default: 4, description: "outputs per decade of axial strain from small_strain_from up to output_strain"}
      dump_strains:
        type: array
        items: {type: number, minimum: 0, quantity: strain}
        default: []
        description: "axial strains at which a run writes its particles (id type radius x y z v f omega) and contacts (atom ids, overlap, F_n, F_t) as LAMMPS dump files, which OVITO reads, into runs/<run>/r<k>.dumps/ (at the first output at or past each strain; [] = none)"
      distribution_strains:
        type: [array, "null"]
        items: {type: number, minimum: 0, quantity: strain}
        default: null
        description: "axial strains at which a run counts its contacts' overlaps and normals into histograms (study.nc, the report's overlap and contact-normal figures), from dumps written as for dump_strains and deleted after unless listed there too; null = the start (0) and final_strain; [] = none"
      thermo_strain: {type: number, exclusiveMinimum: 0, quantity: strain, default: 0.01, description: "axial strain between log lines"}
      cs_window: {type: number, exclusiveMinimum: 0, quantity: strain, default: 0.05, description: "final axial-strain window for critical state (its means are the critical-state values; reached when it shows no trend)"}
      cs_rate_tol: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.02, description: "critical state: the 95 % interval of the window's trend of p' and q, relative to their means, per 1 % of axial strain, lies within +-this"}
      cs_e_tol: {type: number, exclusiveMinimum: 0, maximum: 0.1, default: 0.002, description: "critical state: the same for the void ratio (absolute, per 1 %), on the paths whose volume moves"}
      stop_at_cs: {type: boolean, default: false, description: "end a run at the first segment end (checkpoint_strain) where critical state is reached, instead of at final_strain"}
      cs_min_strain: {type: number, exclusiveMinimum: 0, maximum: 0.5, quantity: strain, default: 0.10, description: "stop_at_cs: no stop before this axial strain"}
      checkpoint_strain: {type: number, exclusiveMinimum: 0, quantity: strain, default: 0.01, description: "axial strain between checkpoints (restart files)"}
  runs:
    type: object
    additionalProperties: false
    properties:
      undrained:
        description: >
          one set of runs (every method x contact x G of its three lists) or a list of such
          sets (their union: a run in two sets is one run)
        oneOf:
          - {$ref: "#/$defs/undrained_set"}
          - {type: array, minItems: 1, items: {$ref: "#/$defs/undrained_set"}}
      drained:
        type: object
        additionalProperties: false
        required: [sigma3]
        properties:
          sigma3: {type: array, minItems: 1, uniqueItems: true, items: {type: number, exclusiveMinimum: 0, maximum: 1.0e9, quantity: stress}, description: "the effective confining stresses sigma'_3 [Pa] of the drained runs, one run each (each consolidated from its preparation to it)"}
          shear_modulus: {type: [number, "null"], exclusiveMinimum: 0, maximum: 1.0e12, default: null, quantity: modulus, description: "G of these runs [Pa]; null = preparation.shear_modulus"}
          contact: {enum: [smooth, rough], default: smooth, description: "contact law of these runs: smooth (Hertz-Mindlin) or rough (Otsubo et al. 2017, section rough)"}
          rolling_frictions: &set_rolling_frictions {type: [array, "null"], minItems: 1, uniqueItems: true, items: {type: number, minimum: 0, maximum: 2}, default: null, description: "rolling frictions mu_roll these runs sweep, one run each (material.rolling for the rest of the model); null = [material.rolling.friction]. A run with mu_roll > 0 has -mr<mu_roll> in its id"}
          # one set's own inertial number: the same field in every set of runs (YAML alias)
          inertial_number: &set_inertial_number {type: [number, "null"], exclusiveMinimum: 0, exclusiveMaximum: 0.1, default: null, description: "the inertial number these runs hold (shear.inertial_number for them alone, e.g. a faster one on the paths an accuracy benchmark covers; the preparations they start from are still made stationary for shear.inertial_number); null: shear.inertial_number"}
      constant_p:
        type: object
        additionalProperties: false
        required: [p]
        properties:
          p: {type: array, minItems: 1, uniqueItems: true, items: {type: number, exclusiveMinimum: 0, maximum: 1.0e10, quantity: stress}, description: "the mean effective stresses p' [Pa] the constant-p' runs hold, one run each"}
          shear_modulus: {type: [number, "null"], exclusiveMinimum: 0, maximum: 1.0e12, default: null, quantity: modulus, description: "G of these runs [Pa]; null = preparation.shear_modulus"}
          contact: {enum: [smooth, rough], default: smooth, description: "contact law of these runs: smooth (Hertz-Mindlin) or rough (Otsubo et al. 2017, section rough)"}
          rolling_frictions: *set_rolling_frictions
          inertial_number: *set_inertial_number
      crushing:
        type: object
        additionalProperties: false
        required: [method, contact, shear_modulus]
        properties:
          method: {enum: [CV, BM], description: "stress path of the crushing run: CV (constant volume) or BM (bulk modulus, air in the pore fluid)"}
          contact: {enum: [smooth, rough], description: "contact law of the crushing run: smooth or rough"}
          shear_modulus: {type: number, exclusiveMinimum: 0, maximum: 1.0e12, quantity: modulus, description: "particle shear modulus G of the crushing run [Pa]"}
          inertial_number: *set_inertial_number
      cyclic:
        type: object
        additionalProperties: false
        required: [methods, contacts, shear_moduli, csr]
        description: >
          stress-controlled cyclic undrained loading from the isotropic state at sigma'_0
          (docs/physics.md section 11): q cycled between +-q_cyc = +-2 CSR sigma'_0 at constant
          volume (CV) or with the pore-fluid law (BM), one run per method x contact x G x CSR
          (x S_r for BM), until the liquefaction thresholds (stop_when), n_max cycles or
          max_strain; the shear section's rate (inertial number), time step and output
          strain apply, and material.rolling.friction; the shear section's dumps, contact
          histograms and critical-state settings are for the monotonic runs alone
        properties:
          methods: {type: array, minItems: 1, uniqueItems: true, items: {enum: [CV, BM]}, description: "stress paths: CV (constant volume) and/or BM (air in the pore fluid, one run per saturation)"}
          contacts: {type: array, minItems: 1, uniqueItems: true, items: {enum: [smooth, rough]}, description: "contact laws: smooth and/or rough (section rough)"}
          shear_moduli: {type: array, minItems: 1, uniqueItems: true, items: {type: number, exclusiveMinimum: 0, maximum: 1.0e12, quantity: modulus}, description: "particle shear moduli G [Pa]"}
          csr: {type: array, minItems: 1, uniqueItems: true, items: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}, description: "cyclic stress ratios CSR = q_cyc / (2 sigma'_0), one run each"}
          saturations: {type: [array, "null"], minItems: 1, uniqueItems: true, items: {type: number, exclusiveMinimum: 0, maximum: 1}, default: null, description: "degrees of saturation S_r of the BM runs, one run each (bm for the rest of the pore fluid); null = [bm.S_r]"}
          waveform: {enum: [triangle, sine], default: triangle, description: "triangle: the axial rate of the shear section (its inertial number held), reversed when q reaches +-q_cyc; sine: q follows q_cyc sin(2 pi t / period) by a servo on the axial strain whose rate is capped at that rate"}
          period: {type: [number, "null"], exclusiveMinimum: 0, default: null, description: "sine: the period [s] (required there); triangle: not used (null)"}
          n_max: {type: integer, minimum: 1, maximum: 10000, default: 50, description: "the most cycles a run is loaded for"}
          double_amplitude_strain: {type: number, exclusiveMinimum: 0, maximum: 0.5, default: 0.05, quantity: strain, description: "liquefaction threshold: the double-amplitude axial strain (the range of eps_a over the last two legs), N_L recorded at its first crossing"}
          pore_pressure_ratio: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.95, description: "liquefaction threshold (initial liquefaction): r_u = 1 - p'/p'_0, i.e. p' <= (1 - r_u) p'_0, N_L recorded at its first crossing"}
          stop_when: {enum: [all, any], default: all, description: "all: a run ends when both thresholds are crossed (both N_L recorded); any: at the first"}
          max_strain: {type: number, exclusiveMinimum: 0, maximum: 0.5, default: 0.15, quantity: strain, description: "a run also ends when |eps_a| reaches this"}
          outputs_per_cycle: {type: integer, minimum: 4, maximum: 1000, default: 40, description: "series rows per cycle (and one wherever |eps_a| has moved shear.output_strain since the last)"}
          checkpoint_cycles: {type: integer, minimum: 1, default: 1, description: "a checkpoint every this many cycles' outputs"}
          dilatancy: {oneOf: [{type: number, minimum: 0}, {const: none}], default: none, description: "BM runs: the largest |d eps_v / d eps_a| per unit axial strain travelled, or none (no such bound: the volume change is Eq. 6 with K_f of Eq. 7, and with bm.air_volume_criterion |eps_v| stays within the air (1 - S_r) n0)"}
          friction_prep: {type: [number, "null"], minimum: 0, maximum: 2, default: null, description: "the interparticle friction of these runs' preparations (a looser sample the larger it is); null = material.friction_prep. Another value is another preparation, id <contact>-G<G>-mp<friction>"}
          inertial_number: *set_inertial_number
  bm:
    type: object
    additionalProperties: false
    default: {}
    description: >
      Bulk-modulus (BM) method constants, the paper's values by default. The bound on the
      volume change is per unit of axial strain (a dilatancy rate), so it does not depend
      on the time step or the strain rate; by default it is the paper's per-step cap taken
      per step of the paper's scene (paper_scene), and the paper's air-volume criterion
      holds |eps_v| within (1 - S_r) n0 (see docs/physics.md).
    properties:
      K_w: {type: number, exclusiveMinimum: 0, quantity: modulus, default: 2.2e9, description: "bulk modulus of water [Pa]"}
      S_r: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.95, description: "degree of saturation, (0, 1]"}
      P_atm: {type: number, exclusiveMinimum: 0, quantity: stress, default: 1.0e5, description: "atmospheric pressure [Pa]"}
      min_pressure_factor: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.25, description: "P_a >= factor * P_atm"}
      continuous_time_factor: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.5, description: "factor on Eq. 6 (Appendix A: 0.5)"}
      max_dilatancy_rate:
        oneOf: [{type: number, minimum: 0}, {const: paper_scene}]
        default: paper_scene
        description: >
          a number >= 0, the largest |d eps_v / d eps_a| one step may apply, or paper_scene:
          the paper's per-step cap over the axial strain per step of its scene at the run's G
      stored_decay_strain:
        oneOf: [{type: number, exclusiveMinimum: 0}, {const: paper_scene}]
        default: paper_scene
        description: >
          a number > 0, the axial strain over which the excess the bound holds back decays
          by 1/e, or paper_scene: the paper's per-step dissipation taken per step of its scene
      air_volume_criterion:
        type: boolean
        default: true
        description: >
          the paper's criterion: |eps_v| never beyond the air in the pore fluid,
          (1 - S_r) n0; the bound is then at most the air still free spread over the axial
          strain left to the final strain
      paper_scene:
        type: object
        additionalProperties: false
        default: {}
        description: >
          the paper's per-step constants and the scene they were set for: its rate and
          smallest radius, and an assumed time-step fraction (the paper gives neither f nor
          its time step), with the run's material and G
        properties:
          max_vol_strain_per_step: {type: number, exclusiveMinimum: 0, default: 2.3e-9, description: "the paper's cap on |volumetric strain| per step"}
          stored_strain_dissipation: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.9999, description: "the paper's factor on the stored excess per step"}
          strain_rate: {type: number, exclusiveMinimum: 0, default: 1.0, description: "the paper's axial strain rate [1/s]"}
          r_min: {type: number, exclusiveMinimum: 0, default: 5.0e-5, description: "the paper's smallest radius [m]"}
          timestep_fraction: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.2, description: "assumed: dt = f * dt_R of the paper's scene"}
  rough:
    type: object
    additionalProperties: false
    default: {}
    description: rough-surface contact law (Otsubo et al. 2017), used by the runs with contact rough
    properties:
      Sq: {type: number, exclusiveMinimum: 0, maximum: 1.0e-4, default: 0.5e-6, description: "rms roughness of each particle [m] (paper 0.5e-6)"}
      sigma: {enum: [sqrt2, sq], default: sqrt2, description: "combined roughness for the delta offsets: sqrt2 = sqrt(2) Sq (default), sq = Sq"}
  crushing:
    type: object
    additionalProperties: false
    default: {}
    description: >
      Particle crushing (fix crush), used by runs.crushing. Defaults are the paper's
      (configs/reference/keishing2020.yaml) and ours for check_every, insert_strain,
      overlap_factor and seed.
    properties:
      weibull_modulus: {type: number, exclusiveMinimum: 0, default: 4.2, description: "Weibull modulus m (paper 4.2)"}
      sigma0_Pa: {type: number, exclusiveMinimum: 0, quantity: stress, default: 7.6e8, description: "characteristic strength at d0 [Pa] (paper 7.6e8)"}
      d0_m: {type: number, exclusiveMinimum: 0, default: 1.29e-3, description: "reference diameter [m] (paper 1.29e-3)"}
      survival_slope:
        oneOf: [{type: number, exclusiveMaximum: 0}, {const: weibull_fit}]
        default: -0.5882
        description: >
          a of the survival line P_s = a sigma/sigma_0,d + b (< 0). Default the Aio sand line of
          the authors' code family (a = -0.5882, b = 1.0: sigma_f uniform on [0, 1.70]
          sigma_0,d; the paper gives no a and b, physics.md section 5); weibull_fit (with
          survival_intercept weibull_fit) is the earlier default, the line fitted to the
          Weibull curve through (1, survival_at_sigma0): a = -1.299, b = 1.669 at m = 4.2
      survival_intercept:
        oneOf: [{type: number, exclusiveMinimum: 0}, {const: weibull_fit}]
        default: 1.0
        description: "b of the survival line (> 0), or weibull_fit (with survival_slope weibull_fit)"
      survival_at_sigma0: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.37, description: "survival at sigma_0,d that the weibull_fit line passes through (paper 0.37); unused with a given line"}
      criterion:
        enum: [max_force, christensen]
        default: max_force
        description: >
          when a particle fails: max_force, the paper's text (its largest normal contact force
          reaches F_f = sigma_f d^2); christensen, the authors' code family (Christensen's
          two-parameter criterion on the grain's average stress tensor, with the uniaxial
          compressive strength from F_f by Russell & Muir Wood's contact pressure, times
          christensen_alpha; lammps_styles/crush_law.h)
      christensen_chi: {type: number, exclusiveMinimum: 0, default: 100.0, description: "criterion christensen: chi = C/T - 1, the ratio of the compressive to the tensile strength less one (the code family's example: 100)"}
      christensen_alpha: {type: number, exclusiveMinimum: 0, default: 0.001, description: "criterion christensen: the factor on the compressive strength (the code family's example: 0.001, 'because the particles tend to be far too strong'); 1 = none"}
      comminution_radius_m: {type: number, exclusiveMinimum: 0, default: 5.0e-5, description: "radius of the fines; r <= it never crushes [m] (paper 5e-5)"}
      check_every: {type: integer, minimum: 1, default: 100, description: "time steps between checks of the failure criterion"}
      insert_strain: {type: number, exclusiveMinimum: 0, quantity: strain, default: 0.0025, description: "axial strain between insertions of fines"}
      overlap_factor: {type: number, minimum: 0, default: 0.01, description: "epsilon of r' = r - (1 + epsilon) max overlap"}
      seed: {type: integer, minimum: 1, default: 20150901, description: "seed of the strengths and of the fines' positions"}
      psd_strains: {type: array, minItems: 1, items: {type: number, minimum: 0, quantity: strain}, default: [0.0, 0.15], description: "axial strains of the PSDs kept (Fig. 6; 0 = before shearing; nearest checkpoint)"}
  benchmark:
    type: object
    additionalProperties: false
    description: benchmarks run by the workflow instead of a study report (configs/bench-*.yaml)
    properties:
      stability:
        type: object
        additionalProperties: false
        minProperties: 1
        description: >
          The stability stress test (demtriax/bench/stability.py): each list is a sweep of one knob, every
          other setting at the study's value; every run of the study is sheared with each value
          (every BM run for bm_dilatancy_rates) unless `runs` names the runs of that sweep.
        properties:
          timestep_fractions:
            type: array
            minItems: 1
            uniqueItems: true
            items: {type: number, exclusiveMinimum: 0, maximum: 20}
            description: the f of dt = f dt_Rayleigh to sweep, for every run (beyond 1 to find the blow-up)
          gains:
            type: array
            minItems: 1
            uniqueItems: true
            items: {type: number, exclusiveMinimum: 0, maximum: 1}
            description: "the servo gain alpha (shear.gain) to sweep; fix triax accepts (0, 1]"
          bm_dilatancy_rates:
            type: array
            minItems: 1
            uniqueItems: true
            items: {type: number, exclusiveMinimum: 0, maximum: 1000}
            description: "the BM bound bm.max_dilatancy_rate (|d eps_v/d eps_a| per step) to sweep, for the BM runs"
          strain_rates:
            type: array
            minItems: 1
            uniqueItems: true
            items: {type: number, exclusiveMinimum: 0, maximum: 1.0e6}
            description: "the axial strain rate shear.strain_rate [1/s] to sweep (quasi-static to far too fast)"
          timestep_safeties:
            type: array
            minItems: 1
            uniqueItems: true
            items: {type: number, exclusiveMinimum: 0, maximum: 4}
            description: "the safety factor shear.timestep_safety of the stiffness time step to sweep (shear.timestep: stiffness for these cases)"
          inertial_numbers:
            type: array
            minItems: 1
            uniqueItems: true
            items: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 0.1}
            description: "the inertial number shear.inertial_number the rate holds, to sweep (rates between 1 and 1e5 /s for these cases)"
          timestep_growths:
            type: array
            minItems: 1
            uniqueItems: true
            items: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
            description: "the stiffness step's largest rise per update shear.timestep_growth to sweep (shear.timestep: stiffness for these cases)"
          timestep_max_fractions:
            type: array
            minItems: 1
            uniqueItems: true
            items: {type: number, exclusiveMinimum: 0, maximum: 2}
            description: "the stiffness step's cap shear.timestep_max_fraction (x dt_Rayleigh) to sweep (shear.timestep: stiffness at timestep_safety 2 for these cases, so that the cap acts)"
          rate_changes:
            type: array
            minItems: 1
            uniqueItems: true
            items: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
            description: "the largest relative change per update shear.rate_change of the rate that holds the inertial number, to sweep (I = 9e-4, rates between 1 and 1e5 /s for these cases)"
          shear_moduli:
            type: array
            minItems: 1
            uniqueItems: true
            items: {type: number, exclusiveMinimum: 0, maximum: 1.0e12, quantity: modulus}
            description: "the particle shear modulus G [Pa] to give the runs, at the study's timestep_fraction"
          confining_stresses:
            type: array
            minItems: 1
            uniqueItems: true
            items: {type: number, exclusiveMinimum: 0, maximum: 1.0e9, quantity: stress}
            description: "the consolidation stress [Pa] of the runs (and the target of drained and constant-p' runs)"
          runs:
            type: object
            additionalProperties: false
            description: "per sweep, the run ids it shears (default: every run; every BM run for bm_dilatancy_rates)"
            properties:
              timestep_fractions: {type: array, minItems: 1, uniqueItems: true, items: {type: string}, description: "the run ids the timestep_fractions sweep shears"}
              gains: {type: array, minItems: 1, uniqueItems: true, items: {type: string}, description: "the run ids the gains sweep shears"}
              bm_dilatancy_rates: {type: array, minItems: 1, uniqueItems: true, items: {type: string}, description: "the run ids the bm_dilatancy_rates sweep shears"}
              strain_rates: {type: array, minItems: 1, uniqueItems: true, items: {type: string}, description: "the run ids the strain_rates sweep shears"}
              shear_moduli: {type: array, minItems: 1, uniqueItems: true, items: {type: string}, description: "the run ids the shear_moduli sweep shears"}
              confining_stresses: {type: array, minItems: 1, uniqueItems: true, items: {type: string}, description: "the run ids the confining_stresses sweep shears"}
              timestep_safeties: {type: array, minItems: 1, uniqueItems: true, items: {type: string}, description: "the run ids the timestep_safeties sweep shears"}
              inertial_numbers: {type: array, minItems: 1, uniqueItems: true, items: {type: string}, description: "the run ids the inertial_numbers sweep shears"}
              timestep_growths: {type: array, minItems: 1, uniqueItems: true, items: {type: string}, description: "the run ids the timestep_growths sweep shears"}
              timestep_max_fractions: {type: array, minItems: 1, uniqueItems: true, items: {type: string}, description: "the run ids the timestep_max_fractions sweep shears"}
              rate_changes: {type: array, minItems: 1, uniqueItems: true, items: {type: string}, description: "the run ids the rate_changes sweep shears"}
          defaults:
            type: object
            additionalProperties: false
            description: "per sweep of a mode the study itself does not use (a fixed rate: no inertial number), the value its margin is measured from"
            properties:
              inertial_numbers: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 0.1, description: "the inertial number I [-] the inertial_numbers sweep measures its margin from, when the study holds a fixed rate"}
      accuracy:
        type: object
        additionalProperties: false
        required: [reference, cases]
        description: >
          Run time against error (configs/bench-accuracy.yaml, demtriax/bench/accuracy.py): every
          case runs the study's runs with its overrides on top of the study's settings, against
          a conservative reference. Overrides are dotted keys of the config, e.g.
          shear.strain_rate: 10; each case's config is validated like a study's.
        properties:
          reference:
            type: object
            description: overrides of the reference case (conservative settings)
            propertyNames: {pattern: "^[A-Za-z_][A-Za-z0-9_]*(\\.[A-Za-z_][A-Za-z0-9_]*)*$"}
          cases:
            type: object
            minProperties: 1
            description: case name -> overrides; the case 'baseline' (no overrides) is required
            propertyNames:
              pattern: "^[A-Za-z0-9_.-]+$"
              not: {const: reference}
            additionalProperties:
              type: [object, "null"]
              propertyNames: {pattern: "^[A-Za-z_][A-Za-z0-9_]*(\\.[A-Za-z_][A-Za-z0-9_]*)*$"}
          chosen:
            type: array
            minItems: 1
            uniqueItems: true
            items: {type: string}
            description: the cases proposed as the study's defaults, reported with their error and speed-up (default [baseline])
      bm:
        type: object
        additionalProperties: false
        required: [variants]
        description: >
          BM sensitivity (configs/bench-bm.yaml, demtriax/bench/bm.py): each variant runs the
          study with its overrides (dotted keys of the config, e.g. bm.S_r: 0.9) on the study's
          replicates; the study itself is the variant 'default'. The config is a study of its
          own too: snakemake with it runs the default variant.
        properties:
          variants:
            type: object
            minProperties: 1
            description: variant name -> overrides
            propertyNames:
              pattern: "^[A-Za-z0-9_.-]+$"
              not: {const: default}
            additionalProperties:
              type: object
              minProperties: 1
              propertyNames: {pattern: "^[A-Za-z_][A-Za-z0-9_]*(\\.[A-Za-z_][A-Za-z0-9_]*)*$"}
      prep:
        type: object
        additionalProperties: false
        required: [variants]
        description: >
          Preparation against its start state on ensembles (configs/bench-prep.yaml,
          demtriax/bench/prep.py): the study itself is the reference preparation (variant
          'reference'); each variant runs it with its overrides (preparation.* keys) on the
          same replicate samples, and its start state, its shear runs' critical-state values
          and its cost are paired differences from the reference.
        properties:
          tolerance: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.05, description: "a variant is harmless on a stress, M, Z or overlap when the 95 % interval of its paired relative difference contains zero and lies within +-this"}
          e0_tolerance: {type: number, exclusiveMinimum: 0, maximum: 0.1, default: 0.005, description: "the same for the void ratio e0, as an absolute difference"}
          fabric_tolerance: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.01, description: "the same for the deviatoric fabric at the start (about 0 for an isotropic packing), as an absolute difference"}
          variants:
            type: object
            minProperties: 1
            description: variant name -> overrides
            propertyNames:
              pattern: "^[A-Za-z0-9_.-]+$"
              not: {const: reference}
            additionalProperties:
              type: object
              minProperties: 1
              propertyNames: {pattern: "^[A-Za-z_][A-Za-z0-9_]*(\\.[A-Za-z_][A-Za-z0-9_]*)*$"}
      crush:
        type: object
        additionalProperties: false
        required: [variants]
        description: >
          Crushing at the validation scale (configs/bench-crush.yaml, demtriax/bench/crush.py):
          the study itself is the variant 'default'; each variant runs its crushing run again
          with its overrides (crushing.* keys only: the uncrushed twin is shared) on the same
          replicates, or on more of them (sample.replicates: the first ones shared).
        properties:
          variants:
            type: object
            minProperties: 1
            description: variant name -> overrides
            propertyNames:
              pattern: "^[A-Za-z0-9_.-]+$"
              not: {const: default}
            additionalProperties:
              type: object
              minProperties: 1
              propertyNames: {pattern: "^(crushing\\.[A-Za-z_][A-Za-z0-9_]*|sample\\.replicates)$"}
      pace:
        type: object
        additionalProperties: false
        required: [variants]
        description: >
          Rate and time step against accuracy on ensembles (configs/bench-pace.yaml,
          demtriax/bench/pace.py): the study itself is the quasi-static reference (variant
          'reference'); each variant runs it with its overrides on the same replicates, and its
          errors are paired differences from the reference.
        properties:
          tolerance: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.05, description: "a variant is harmless on a quantity when the 95 % interval of its paired relative error contains zero and its half-width is at most this"}
          variants:
            type: object
            minProperties: 1
            description: variant name -> overrides
            propertyNames:
              pattern: "^[A-Za-z0-9_.-]+$"
              not: {const: reference}
            additionalProperties:
              type: object
              minProperties: 1
              propertyNames: {pattern: "^[A-Za-z_][A-Za-z0-9_]*(\\.[A-Za-z_][A-Za-z0-9_]*)*$"}
  slurm:
    type: object
    additionalProperties: false
    default: {}
    description: >
      Cluster execution (profiles/slurm, docs/cluster.md). Only how jobs are
      submitted and ranks started; no result depends on it.
    properties:
      partition: {type: [string, "null"], default: null, description: "SLURM partition of the LAMMPS jobs; null = --default-resources slurm_partition=... or the cluster's default"}
      account: {type: [string, "null"], default: null, description: "SLURM account of the LAMMPS jobs; null = --default-resources slurm_account=... or none"}
      launcher: {enum: [auto, srun, mpirun], default: auto, description: "how ranks > 1 are started: auto = srun inside a SLURM job, the MPICH wheel's mpirun elsewhere"}
      srun_mpi: {type: string, pattern: "^[A-Za-z0-9_]+$", default: pmi2, description: "srun --mpi=<this> (pmi2 for the MPICH wheel; pmix for an Open MPI build)"}
$defs:
  undrained_set:
    type: object
    additionalProperties: false
    required: [methods, contacts, shear_moduli]
    properties:
      methods: {type: array, minItems: 1, uniqueItems: true, items: {enum: [CV, BM]}, description: "stress paths: CV (constant volume) and/or BM (bulk modulus, air in the pore fluid)"}
      contacts: {type: array, minItems: 1, uniqueItems: true, items: {enum: [smooth, rough]}, description: "contact laws: smooth (Hertz-Mindlin) and/or rough (section rough)"}
      shear_moduli: {type: array, minItems: 1, uniqueItems: true, items: {type: number, exclusiveMinimum: 0, maximum: 1.0e12, quantity: modulus}, description: "particle shear moduli G [Pa]; every method x contact runs at each"}
      rolling_frictions: *set_rolling_frictions
      inertial_number: *set_inertial_number
