# Road geometry (METHOD.md section 3): the default 12-curve road unless a road file is given.
road:
  # CSV of curves (start_station, end_station, direction, radius); null = default road
  road_file: null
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
  # manifest of runs (file, participant, day, hcr, ff, trial, training)
  runs_manifest: data/raw/synthetic/runs.csv
  # folder of the canonical Parquet runs
  out_dir: data/processed/runs
  # canonical channel -> {column, unit}; channels not listed are read under their canonical name and unit
  columns: {}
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

# Segmentation of each curve into prepositioning and curve phase (METHOD.md section 3).
segment:
  # duration of the prepositioning phase before curve start [s]
  prepositioning_s: 5.0
  # duration of the curve phase from curve start [s]
  curve_s: 6.0
  # where curve starts come from: the road geometry, or the logged curvature alone
  source: road
  # |curvature| above which the car is in a curve (curvature source) [1/m]
  curvature_threshold: 0.0001
  # shortest stretch above the threshold that counts as a curve (curvature source) [m]
  min_curve_length_m: 50.0

# Rule-based 7-class trajectory classifier (METHOD.md section 4).
classify:
  # half-width of the centreline band [m]
  band_m: 0.1

# Reference trajectories (HCR) from day-1 driving (METHOD.md section 5).
hcr:
  # station step of the resampled lateral profile [m]
  grid_step_m: 0.5
  # steering ratio R_s from road-wheel to steering-wheel angle
  steering_ratio: 16.0

# Torque, conflict and driving metrics per curve and phase (METHOD.md section 7).
metrics:
  # name of the conflict definition in pipeline.metrics.conflict.DEFINITIONS
  conflict_definition: thesis
  # w: driver torque must exceed w * max|T_hsc| of the window to count as conflict
  weber_fraction: 0.1
  # aggregation of curves per participant x condition x direction x phase
  aggregate: median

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

# Analysis of the CARS and Van der Laan questionnaires (METHOD.md section 8).
subjective:
  # long-format questionnaire answers, one row per participant and condition
  questionnaires: data/raw/questionnaires.csv

# Offline simulation of driver + FDCA controller + steering wheel (METHOD.md section 10).
sim:
  # simulation time step [s]
  dt_s: 0.01

# Synthetic thesis-scale experiment generated with the simulation (labelled synthetic).
synth:
  # random seed; the dataset is a deterministic function of it
  seed: 2020
  # folder of the synthetic raw logs, runs.csv and participants.csv
  out_dir: data/raw/synthetic

# The HTML report.
report:
  # title of reports/index.html
  title: hsc-pipeline report
