# The experiment analysed: this repository is the demo project (synthetic logs + the thesis's real questionnaires).
experiment:
  # manifest = a lab's own logs listed in `manifest`; synthetic = the demo (hsc synth generates the logs and their manifest first)
  source: synthetic
  # manifest of runs (file, participant, day, the within factors, trial, training); participants.csv beside it
  manifest: data/raw/synthetic/runs.csv
  # long-format questionnaire answers; null = no subjective stage
  questionnaires: data/raw/questionnaires.csv

# The experiment's design: between-subject groups, within factors of the haptic session, sessions.
design:
  # between-subject groups (values of participants.csv `group`), in table and figure order; 1 group = within-only analyses
  groups: [R3L5, curve_cutters]
  # within factors of the haptic session -> their levels, in order (manifest and questionnaire columns of these names)
  within: {hcr: [R4L4, R3L5, R2L1, Personalised], ff: [0.5, 0.92]}
  # which within factor is the reference trajectory the controller follows and which its feedforward gain (null = none)
  roles: {reference: hcr, gain: ff}
  # the manifest's `day` values of the manual and the haptic session; manual: null = no manual session
  sessions: {manual: 1, haptic: 2}
  # training conditions of the haptic session (run first by hsc schedule; excluded from the analyses)
  training: [{hcr: R4L4, ff: 0.92}]

# Road geometry (METHOD.md section 3): the default 12-curve road unless a road file is given.
road:
  # CSV of curves (start_station, end_station, direction, radius); null = default road
  road_file: null
  # CSV of the road's centreline vertices x, y [m] in the logs' coordinates and driving order (e.g. every 0.5 m); station/lateral by projection on it, curves from its curvature; overrides road_file and the default road
  centreline_file: null
  # window of the order-2 Savitzky-Golay smoothing of the centreline's curvature (0 = none) [m]
  centreline_smoothing_m: 5.0
  # |curvature| of the smoothed centreline above which the road is in a curve [1/m]
  centreline_curvature_threshold: 0.0001
  # shortest stretch above the threshold that is a curve of the centreline [m]
  centreline_min_curve_m: 50.0
  # fixed driving speed V [m/s] (80 km/h)
  speed_mps: 22.22
  # width of the single lane [m]
  lane_width_m: 3.6
  # width of the car [m]
  car_width_m: 1.8
  # radius of every curve's arc [m]
  radius_m: 204.0
  # length of the entry and of the exit clothoid [m]
  clothoid_m: 40.0
  # length of the constant-radius arc [m]
  arc_m: 53.3
  # length of each straight [m]
  straight_m: 240.0
  # curve directions in road order (L = left, R = right)
  directions: LRRLRLLRLRRL

# Ingest of raw simulator logs into canonical Parquet runs (METHOD.md section 2).
ingest:
  # folder of the canonical Parquet runs
  out_dir: data/processed/runs
  # a simulator's log layout: joan = the JOAN data recorder's CSV (column map, time format, CARLA frame; docs/ingest.md); ingest.columns and ingest.frame entries override it
  preset: null
  # canonical channel -> {column, unit, scale, sign}; channels not listed are read under their canonical name and unit
  columns: {}
  # the logs' world frame: {origin_m: [x0, y0], rotation_deg, mirror_y}, applied to x, y, psi and to road.centreline_file
  frame:
    # the pipeline's origin in the logs' coordinates, subtracted first [m]
    origin_m: [0.0, 0.0]
    # counter-clockwise rotation applied last to x, y (and added to psi) [deg]
    rotation_deg: 0.0
    # negate y and psi after the shift (a left-handed frame, e.g. CARLA / Unreal)
    mirror_y: false
  # declared sampling rate of the logs [Hz]
  sample_rate_hz: 100.0
  # relative deviation of the median sampling rate from the declared one that is an error
  sample_rate_tolerance: 0.05
  # longest run of missing (NaN) samples in a channel that is interpolated; longer is an error [s]
  max_gap_s: 0.2
  # store channels as float32 (time and station stay float64)
  float32: true
  # parallel worker processes; 0 = number of cores
  workers: 0
  # field separator of text logs: auto (detected from the header: , ; tab | or whitespace), whitespace, or one character
  csv_delimiter: auto
  # decimal mark of text logs; auto = ',' when the separator is not ',' and numbers are written with a comma
  decimal: auto
  # text logs have a row of units under the header; null = detected (a first row with no number)
  units_row: null
  # column names of header-less text logs (the first line is then data); null = the first line is the header
  column_names: null
  # cells of text logs that mean a missing sample (SimCreator/SimObserver .dat write '.')
  missing_values: ['', ., NaN, nan, NA]
  # how t is written: number (in t's unit), clock (HHMMSS plus microseconds, strftime %H%M%S%f) or datetime (ISO 8601, e.g. 2020-06-01 14:25:30.123456)
  time_format: number
  # a logged or derived |lateral| beyond this is an error (a wrong unit, frame or road) [m]
  max_abs_lateral_m: 10.0
  # a steering-wheel angle declared in rad whose 99th percentile of |steer| exceeds this is taken to be in degrees (an error) [rad]
  max_steer_rad: 3.1416
  # a heading declared in rad whose 99th percentile of |d psi/dt| exceeds this is taken to be in degrees (an error) [rad/s]
  max_yaw_rate_rad_s: 1.5

# Segmentation of each curve into prepositioning and curve phase (METHOD.md section 3).
segment:
  # duration of the prepositioning phase before curve start [s]
  prepositioning_s: 5.0
  # duration of the curve phase from curve start [s] (curve_window: fixed_s)
  curve_s: 6.0
  # choice (METHOD.md section 3): the instant the curve phase starts (and the prepositioning phase ends): the start of the entry clothoid (clothoid_start), or the start of the constant-radius arc (arc_start)
  curve_start: clothoid_start
  # choice (METHOD.md section 3): end of the curve phase: curve_s seconds after its start (fixed_s), or where the car reaches the curve's end, the end of the exit clothoid (to_curve_end)
  curve_window: fixed_s
  # where curve starts come from: the road geometry, or the logged curvature alone
  source: road
  # |curvature| above which the car is in a curve (curvature source) [1/m]
  curvature_threshold: 0.0001
  # shortest stretch above the threshold that counts as a curve (curvature source) [m]
  min_curve_length_m: 50.0
  # curvature source: curve start/end where the straight-line fit of |curvature| on the clothoid edge reaches 0 (extrapolate), or at the threshold crossing itself (threshold)
  onset: extrapolate
  # curvature source, extrapolate: fit the edge on samples from the threshold up to this fraction of the curve's peak |curvature|
  onset_fit_fraction: 0.9

# Rule-based 7-class trajectory classifier (METHOD.md section 4).
classify:
  # half-width of the centreline band [m]
  band_m: 0.1
  # width of the hysteresis zone centred on each band edge: the car is on a side once |lateral| > band_m + hysteresis_m/2 and back in the band once |lateral| < band_m - hysteresis_m/2 (0 = plain thresholds) [m]
  hysteresis_m: 0.01
  # seconds before curve start over which the band state is tracked, so that the hysteresis state at curve start is known (0 = from the curve-start sample alone) [s]
  lead_in_s: 1.0
  # off road when |lateral| > lane_width_m/2 + off_road_car_fraction * car_width_m (0.5 = the whole car outside the lane, -0.5 = a wheel on the lane edge)
  off_road_car_fraction: 0.5
  # a time step between samples of the curve phase longer than this means missing samples: the curve is unclassified [s]
  max_sample_gap_s: 0.05
  # choice (METHOD.md section 4): a car inside the band at curve start takes as entry side the side it first leaves the band to (first_side_left), or is class 4 unless it later crosses the band from one side to the other, then as first_side_left (literal_table: the thesis's table, entry 'in band' = class 4)
  band_entry: first_side_left
  # choice (METHOD.md section 4): a curve with 3 or more transitions is class 1 / 7 as with 2 (severe_class), or class 0 with reason many_transitions (unclassified; the thesis's table defines the severe classes by 2 transitions)
  many_transitions: severe_class
  # choice (METHOD.md section 4): a tie of the dominant class goes to the class more frequent in the later run, then to the lower class number (later_run_then_lower), or stays unresolved: dominant class 0, label e.g. R0L5 (unresolved)
  dominant_tie: later_run_then_lower

# Reference trajectories (HCR) from day-1 driving (METHOD.md section 5).
hcr:
  # station step of the resampled lateral profile [m]
  grid_step_m: 0.5
  # steering ratio R_s from road-wheel to steering-wheel angle
  steering_ratio: 16.0
  # class pairs R<right>L<left> whose class-average HCR is built; null (default) = the levels of the reference factor (design.roles.reference) that are class pairs, in design order (the demo's R4L4, R3L5, R2L1; none for levels such as inner/centre/outer)
  class_pairs: null
  # choice (METHOD.md section 5): the centreline HCR, also used for every class-4 direction of a class pair (R4L4 = the centreline): zero = exact zero offset, driver_model = the path of the sim section's Saleh driver model (centreline tuning) driving the curve alone, as the thesis generated it
  centreline: zero
  # choice (METHOD.md section 5): where the class-average HCRs come from: day1 = the current experiment's day-1 drivers, or PATH = a folder of earlier day-1 canonical runs (as hsc ingest writes them), classified with the classify section (the thesis built them from an earlier experiment); personalised HCRs always come from the current day 1
  class_average_source: day1
  # length of the raised-cosine blend outside each curve window: the profile's edge value and slope are faded to zero over this distance on the straight [m]
  taper_m: 30.0
  # length of the Savitzky-Golay window (cubic) for the lateral slope and second derivative used for heading and path curvature (0 = plain finite differences) [m]
  derivative_window_m: 5.0
  # how the reference steering-wheel angle delta_R follows from the path curvature (METHOD.md section 5): steady_state = the steady-state bicycle model R_s (L + K_us V^2) kappa_P (lags the car's yaw / side-slip response in the clothoids), dynamic (default: the only one whose centreline HCR the controller alone follows within 0.1 m) = the inverse of the bicycle model's steering-wheel angle -> path curvature dynamics applied along the whole road (non-causally: it anticipates the curvature) behind a zero-phase low-pass of steer_lowpass_hz (pipeline.sim.vehicle.dynamic_steering_wheel_angle)
  steer_model: dynamic
  # corner frequency f_c of the zero-phase low-pass 1/(1 + (f/f_c)^4) of steer_model: dynamic [Hz] (choice; for f_c >= 1 Hz it changes the controller-alone tracking of the centreline HCR by < 2 mm)
  steer_lowpass_hz: 2.0
  # psi of the reference (METHOD.md section 5): the offset path's tangent (tangent) or the yaw angle a car holds on it in steady state, tangent minus the steady-state side-slip of the bicycle model (yaw, default; the FDCA heading feedback then does not fight the side-slip)
  reference_heading: yaw

# Torque, conflict and driving metrics per curve and phase (METHOD.md section 7).
metrics:
  # name of the conflict definition in pipeline.metrics.conflict.DEFINITIONS
  conflict_definition: thesis
  # w: driver torque must exceed w * max|T_hsc| of the window to count as conflict
  weber_fraction: 0.1
  # choice (METHOD.md section 7): where max|T_hsc| of the Weber threshold is taken: curve_window = the curve's prepositioning + curve window, run = the whole run (the thesis: 'percentage of time of the trial')
  conflict_max_window: curve_window
  # choice (METHOD.md section 7): conflict_torque_nm = mean |T_hsc - T_dr| over the conflict samples, 0 when none (mean_in_conflict), or mean of O(t) |T_hsc - T_dr| over the phase (time_weighted)
  conflict_torque: mean_in_conflict
  # aggregation of curves per participant x condition x direction x phase
  aggregate: median
  # choice (METHOD.md section 7): measured haptic runs of a condition that count, per participant and condition: all (pooled), first or last (lowest / highest trial; the thesis analysed one run per condition); the day-2 reclassification follows it
  day2_runs: all
  # appendix_e_threshold: in the curve phase |T_driver| must exceed (1 + this) * mean |T_driver| of the prepositioning phase
  curve_threshold_fraction: 0.2
  # steering reversal rate: smallest steering-wheel angle change that counts as a reversal [deg]
  srr_gap_deg: 2.0
  # steering reversal rate: cut-off of the 2nd-order zero-phase Butterworth low-pass [Hz]
  srr_cutoff_hz: 0.6
  # steering reversal rate of a phase: reversals found on the whole run's filtered signal and counted in the phase where they complete (whole_run), or the phase filtered and walked alone as the reference MATLAB code does, whose first sample is then a stationary point (window)
  srr_window: whole_run
  # steering entropy: resampling interval of the 2nd-order Taylor prediction (Nakayama et al. 1999: 150 ms) [s]
  entropy_interval_s: 0.15
  # steering entropy: alpha = this percentile of |prediction error| of the baseline [%]
  entropy_alpha_percentile: 90.0
  # steering entropy: baseline of alpha: manual = the participant's measured runs without controller, pooled (NaN without any), own_run = each run's own whole signal
  entropy_baseline: manual
  # time-to-line-crossing values above this (or no crossing at all) are reported as this value [s]
  tlc_cap_s: 20.0
  # parallel worker processes over runs; 0 = number of cores, 1 = no parallelism
  workers: 0

# Statistics engine: mixed ANOVA and sphericity corrections (METHOD.md section 8).
stats:
  # sphericity correction reported as applied: auto = GG where Mauchly p < alpha
  correction: auto
  # significance level for Mauchly's test under the auto policy
  alpha: 0.05

# Mixed ANOVAs of the objective measures of the haptic session (METHOD.md section 8).
objective:
  # columns of condition_metrics.csv analysed, each per direction and phase
  measures: [driver_torque_nm, conflict_time_pct, conflict_torque_nm, feedback_torque_nm]
  # participant of the per-driver time-series and trajectory figures; null = the first participant of the data
  figure_participant: null
  # driver labels (driver_labels.csv) compared in the conflict sub-group figure
  subgroups: [R2L1, R2L2]
  # pairwise comparisons after each ANOVA (objective_pairwise.csv, objective_emmeans.csv): SPEC 'A' (levels of A averaged over the other factors) or 'A|B' (at each level of B), A and B within factors of design.within or group; specs naming group are left out with one group; null = the first within factor overall, at each level of every other within factor and at each group (thesis design: [hcr, hcr|ff, hcr|group])
  # (the demo adds `ff`: H.V compares the FF levels averaged over the HCRs)
  pairwise: [hcr, ff, hcr|ff, hcr|group]
  # p-value adjustment of the pairwise comparisons; each spec and each level of its B factor is one family (as emmeans)
  padjust: holm
  # specs of objective.pairwise whose significant comparisons are marked in the interaction figures ([] = no marks; null = the first within factor, e.g. [hcr])
  figure_pairwise: [hcr]

# Analysis of the CARS and Van der Laan questionnaires (METHOD.md section 8).
subjective:
  # Van der Laan items averaged into usefulness (only complete item sets are scored)
  usefulness_items: [q1, q3, q5, q7, q9]
  # Van der Laan items averaged into satisfaction (only complete item sets are scored)
  satisfaction_items: [q2, q4, q6, q8]
  # numpy quantile method of the quartiles and IQR ('linear' = R type 7, the R/pandas default)
  quantile_method: linear
  # p below this is marked '**'
  significance_strong: 0.01
  # p up to and including this is marked '*'
  significance_weak: 0.05
  # CARS figure: equal ratings of a group and condition are spread side by side over at most this half-width (condition spacing = 1)
  jitter_width: 0.15
  # within factor the Friedman tests (and their Wilcoxon follow-ups and the figures' colours) run across, at each level of the others; null = design.roles.reference when declared, else the first factor of design.within
  friedman_across: null

# Offline simulation of driver + FDCA controller + steering wheel (METHOD.md section 10).
sim:
  # run the offline simulation stage (hsc simulate) as part of hsc run / dvc repro
  enabled: true
  # simulation time step [s] (100 Hz)
  dt_s: 0.01
  # how exogenous inputs (curvature, reference) vary within a step of the exact discretisation: zero-order hold (constant) or first-order hold (linear, exact for the piecewise-linear clothoid curvature)
  input_hold: zoh
  # linear bicycle model parameters
  vehicle: {J: 1810.0, M: 1476.0, R_s: 16.0, V: 22.22, c_f: 65000.0, c_r: 57000.0, l_f: 1.127, l_r: 1.485, l_s: 5.0}
  # Saleh et al. (2011) driver model and its tunings
  driver: {far_point_delta_m: 1.8, far_point_radius_m: 204.0, neuromuscular_s: 0.1, tau_p_s: 0.04, tunings: {centreline: {K_c: 18.0, K_p: 1.5, T_L: 3.0, T_l: 1.0}, counter_curve_cutting: {K_c: 5.0, K_p: 1.4, T_L: 3.0, T_l: 1.0}, curve_cutting: {K_c: 15.0, K_p: 2.7, T_L: 3.0, T_l: 1.0}}}
  # named steering-wheel parameter sets: thesis simulation and re-identified for the experiment
  wheel_sets: {experiment: {B_w: 0.1114, J_w: 0.0258, K_w: 0.4984}, thesis_simulation: {B_w: 0.03, J_w: 0.005, K_w: 1.0}}
  # name of the wheel parameter set (a key of wheel_sets) used by the simulation
  wheel: thesis_simulation
  # corner of the filter s/(s/w + 1) on each derivative of the angle -> torque wheel dynamics [rad/s]
  derivative_filter_rad_s: 20.0
  # FDCA controller and torque sharing
  controller: {K_LoHA: 0.0, K_LoHS: 0.92, K_SoHF: 1.5, K_psi_per_deg: 0.03, K_s: 0.08, feedforward: identity, ff_lowpass_rad_s: 20.0, sharing: complement, thesis_k_co_dr: 0.37, thesis_k_co_fdc: 0.63}
  # direction of the single curve of the scenario grid
  curve_direction: left
  # radius of the scenario curve's arc [m] (as the road section's radius_m)
  curve_radius_m: 204.0
  # length of the scenario curve's entry and exit clothoids [m]
  curve_clothoid_m: 40.0
  # length of the scenario curve's arc [m] (40 + 53.3 + 40 m = 6 s at 80 km/h)
  curve_arc_m: 53.3
  # straight driven before the scenario curve [s] (choice)
  pre_straight_s: 1.0
  # straight driven after the scenario curve [s] (choice)
  post_straight_s: 3.0
  # HCR of the grid from the driver-alone run: its recorded lateral, heading and wheel angle (recorded), or its lateral only with heading and wheel angle derived from the path (derived, as METHOD section 5)
  hcr_reference: recorded
  # wheel angle of a reference without a steer column (e.g. hcr_reference: derived), from its path curvature: steady_state = the steady-state bicycle model (METHOD section 5), dynamic = the inverse bicycle dynamics applied non-causally behind a zero-phase low-pass (as hcr.steer_model)
  derived_steer_model: steady_state
  # corner frequency of the zero-phase low-pass 1/(1 + (f/f_c)^4) of derived_steer_model: dynamic [Hz] (as hcr.steer_lowpass_hz)
  derived_steer_lowpass_hz: 2.0
  # driver tunings of the grid (names of driver.tunings)
  grid_drivers: [centreline, curve_cutting, counter_curve_cutting]
  # HCR tunings of the grid: the driver-alone run of these tunings
  grid_hcrs: [centreline, curve_cutting, counter_curve_cutting]
  # feedforward gains K_LoHS of the grid
  grid_k_lohs: [0.5, 0.92]
  # w of the thesis conflict definition, max |T_hsc| over the whole scenario window
  weber_fraction: 0.1
  # |lateral| beyond which a simulation counts as diverged (unstable configuration) and raises an error [m]
  divergence_lateral_m: 20.0

# Sensitivity of the headline quantities to the analysis choices, one alternative reading at a time (docs/sensitivity.md).
sensitivity:
  # run the sensitivity stage (hsc sensitivity): recompute the headline quantities under each reading (the demo: true; a new project: false)
  enabled: true
  # alternative readings tried one at a time, each 'section.key=value' of the classify, segment or metrics section (default: every alternative analysis reading of METHOD.md's choices)
  readings:
    - metrics.conflict_max_window=run
    - metrics.conflict_torque=time_weighted
    - classify.band_entry=literal_table
    - classify.many_transitions=unclassified
    - segment.curve_start=arc_start
    - segment.curve_window=to_curve_end
    - classify.dominant_tie=unresolved
    - metrics.day2_runs=first
    - metrics.day2_runs=last
    - metrics.srr_window=window
  # day-1 driver labels whose share and count are headline quantities (H.I: the R3L5 share, the count of R4L4 drivers)
  labels: [R3L5, R4L4, R2L1]
  # condition_metrics.csv columns whose mean per HCR x FF, FF change and ANOVA main effects are headline quantities
  measures: [conflict_time_pct, conflict_torque_nm, srr_per_min]
  # parallel worker processes over runs; 0 = number of cores, 1 = no parallelism
  workers: 0

# How every figure of the pipeline is drawn and saved (a params dependency of every figure-making stage).
figures:
  # file formats of every figure: png (default; what the report embeds), pdf and/or svg (vector, for a journal) on request
  formats: [png]
  # figure widths [mm]: every figure is drawn at the single or the double column width
  width_mm: {single: 88.0, double: 180.0}
  # true = no figure titles and no stamps (the caption says what a title would; figures of synthetic data keep 'synthetic' in their file names)
  journal: false
  # resolution of PNG files [dots per inch] at the declared width
  dpi: 200
  # axis and legend label of each within factor (matplotlib mathtext allowed), e.g. {hcr: HCR, ff: 'K$_{LoHS}$'}; a factor not listed is labelled by its name
  factor_labels: {hcr: HCR, ff: 'K$_{LoHS}$'}

# Synthetic thesis-scale experiment generated with the simulation (labelled synthetic).
synth:
  # random seed; the dataset is a deterministic function of it
  seed: 2020
  # folder of the synthetic raw logs, runs.csv and participants.csv
  out_dir: data/raw/synthetic
  # default size: a key of scales (full, small)
  scale: full
  # named sizes: full = the thesis (85 day-1 drivers, 16 + 16 on day 2, 12 curves); small = for tests (12 drivers, 4 + 4, 4 curves, all 8 conditions)
  scales: {full: {class_mix: {R1L1: 0.03, R2L1: 0.12, R2L2: 0.12, R2L3: 0.04, R2L5: 0.12, R3L2: 0.08, R3L3: 0.05, R3L5: 0.33, R3L6: 0.03, R3L7: 0.02, R5L5: 0.02, R6L5: 0.04}, directions: null, n_day1: 85, n_day2_cutters: 16, n_day2_r3l5: 16}, small: {class_mix: {R1L1: 0.08, R2L1: 0.25, R2L2: 0.17, R2L5: 0.1, R3L5: 0.4}, directions: LRRL, n_day1: 12, n_day2_cutters: 4, n_day2_r3l5: 4}}
  # processes simulating runs in parallel
  workers: 2
  # steering-wheel parameter set of the sim section (a key of sim.wheel_sets); the thesis experiment's re-identified wheel
  wheel: experiment
  # F(s) of the controller's feedforward (as sim.controller.feedforward); the thesis experiment used the inverse wheel dynamics
  feedforward: inverse_wheel
  # share of the driver torque on the wheel; 1 = physical sum (the preview driver pushes through its arm, see docs/synthetic_data.md)
  k_co_driver: 1.0
  # share of the controller torque on the wheel; 1 = physical sum
  k_co_hsc: 1.0
  # feedforward gains K_LoHS of the day-2 conditions
  ff_gains: [0.5, 0.92]
  # day-2 reference trajectories; R4L4 = centreline, R<r>L<l> = class average of day-1 drivers of that label, Personalised = the driver's own day-1 mean
  hcrs: [R4L4, R3L5, R2L1, Personalised]
  # HCR of the haptic day-2 training run
  training_hcr: R4L4
  # K_LoHS of the haptic day-2 training run
  training_ff: 0.92
  # between-driver variation: sd of the log of each driver's scaling of the class offsets (pre, apex, exit) [-]
  driver_offset_sd: 0.25
  # curve-to-curve variation: sd of a per-curve shift of each offset knot [m]
  curve_jitter_m: 0.06
  # mean share of a driver's curves driven with a neighbouring class's shape (per-driver share ~ Beta with this mean)
  off_class_mean: 0.32
  # a + b of the per-driver Beta distribution of that share (larger = drivers more alike)
  off_class_concentration: 8.0
  # range of a driver's prepositioning onset (first knot of the desired profile) before curve start (uniform; per-curve values are clipped to it) [s]; the measured onset of the lateral deviation comes 0.3-1 s later (the smooth ramp, the car's lag)
  onset_range_s: [4.0, 7.0]
  # sd of the per-curve variation of the onset [s]
  onset_jitter_s: 0.3
  # range of the time before curve start at which the prepositioning offset is reached (uniform) [s]
  pre_hold_range_s: [0.2, 1.0]
  # relative spread of each driver's steering gains and noise level (uniform +-) [-]
  gain_spread: 0.15
  # Beta(a, b) of the drivers' adaptation to the controller's reference (0 = ignores it, 1 = adopts it)
  adaptation_beta: [2.0, 2.0]

# The HTML report (reports/index.html): tables, figures, provenance, hypotheses.
report:
  # title of reports/index.html
  title: 'Haptic shared control: driver acceptance of trajectory type'
  # jinja2 template of the report, relative to the project folder (copy pipeline/report/templates/report.html.j2 and edit it); null = the package's generic template
  template: report_template.html.j2
  # embed figures (downscaled for screen) so that index.html is one self-contained file; the full resolution is linked
  embed_figures: true
  # embedded figures wider than this are downscaled to it [px]
  figure_max_width_px: 1000
  # rows of a table shown in the report (the CSV keeps all)
  max_table_rows: 200
  # the study's hypotheses as declared tests (docs/report.md); empty = no hypotheses section
  # (the demo: the thesis's five, Ghys 2020 section III-I; the tests are this project's choice)
  hypotheses:
    - id: H.I
      text: "The most frequent day-1 driver class is R3L5, with more than 30 % of the drivers, and no driver naturally drives true centreline (R4L4)."
      combine: all
      tests:
        - {kind: share, measure: label, value: R3L5, predicted: most_frequent, threshold: 0.30}
        - {kind: share, measure: label, value: R4L4, statistic: count, predicted: less, threshold: 1}
    - id: H.II
      text: "The class-average HCR of the driver's own class and the personalised HCR lead to equivalent conflicts (and equivalent subjective usefulness and satisfaction): equal acceptance."
      combine: all
      tests:
        - {kind: equivalence, measure: conflict_time_pct, contrast: {factor: hcr, a: R3L5, b: Personalised}, subset: {group: R3L5}, bounds: [-2.0, 2.0]}
        - {kind: equivalence, measure: conflict_torque_nm, contrast: {factor: hcr, a: R3L5, b: Personalised}, subset: {group: R3L5}, bounds: [-0.05, 0.05]}
        - {kind: equivalence, measure: conflict_time_pct, contrast: {factor: hcr, a: R2L1, b: Personalised}, subset: {group: curve_cutters}, bounds: [-2.0, 2.0]}
        - {kind: equivalence, measure: conflict_torque_nm, contrast: {factor: hcr, a: R2L1, b: Personalised}, subset: {group: curve_cutters}, bounds: [-0.05, 0.05]}
    - id: H.III
      text: "An HCR that follows a more optimal trajectory than the driver's natural driving (higher minimum time-to-lane-crossing, lower maximum lateral acceleration) gives lower conflict and higher acceptance than less optimal ones."
      combine: all
      tests:
        - {kind: contrast, measure: conflict_time_pct, contrast: {factor: hcr, a: "@optimal", b: "@others"}, subset: {phase: curve}, predicted: less}
        - {kind: contrast, measure: conflict_torque_nm, contrast: {factor: hcr, a: "@optimal", b: "@others"}, subset: {phase: curve}, predicted: less}
        - {kind: contrast, measure: cars, table: subjective_wilcoxon, contrast: {factor: hcr, a: "@optimal", b: "@others"}, predicted: greater}
    - id: H.IV
      text: "The centreline HCR (R4L4) causes the highest driver torques and gets the worst subjective ratings, i.e. a low acceptance."
      combine: all
      tests:
        - {kind: contrast, measure: driver_torque_nm, contrast: {factor: hcr, a: R4L4, b: "@others"}, subset: {phase: curve}, predicted: greater}
        - {kind: contrast, measure: cars, table: subjective_wilcoxon, contrast: {factor: hcr, a: R4L4, b: "@others"}, predicted: less}
    - id: H.V
      text: "A higher feedforward gain (K_LoHS 0.92 vs 0.5) increases objective acceptance by reducing conflict, but gives lower subjective satisfaction and usefulness."
      combine: all
      tests:
        - {kind: contrast, measure: conflict_time_pct, contrast: {factor: ff, a: 0.92, b: 0.5}, predicted: less}
        - {kind: contrast, measure: conflict_torque_nm, contrast: {factor: ff, a: 0.92, b: 0.5}, predicted: less}
        - {kind: contrast, measure: satisfaction, table: subjective_wilcoxon, contrast: {factor: ff, a: 0.92, b: 0.5}, predicted: less}
        - {kind: contrast, measure: usefulness, table: subjective_wilcoxon, contrast: {factor: ff, a: 0.92, b: 0.5}, predicted: less}
