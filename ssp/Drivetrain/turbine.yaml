# The reference turbine around the gear stage: defined once, here.  Every value has its source.
# Read by hgrbs_tools.turbine.definition (python -m hgrbs_tools.turbine.definition regenerates everything derived from it:
# ssp/Drivetrain/rosco/tuning.yaml, DISCON.IN and Cp_Ct_Cq.txt; docs/turbine.md says what the turbine is).
#
# Sources:
#   [WP]   WindPACT 1.5 MW reference turbine, FAST v7 model by J. Rinker (2016), WISDEM/Ref_Turbines,
#          WindPACT/fast_input_files/v7/WindPACT_1.5MW/WindPACT_1.5MW.fst; Rinker & Dykes, "WindPACT
#          Reference Wind Turbines", NREL/TP-5000-67667 (2018).
#   [WPB]  WindPACT 1.5 MW baseline blade and rotor (Malcolm & Hansen, NREL/SR-500-32495; tabulated in
#          Spera (ed.), Wind Turbine Technology, 2nd ed., ASME 2009, Table 11-5).
#   [R28]  NREL 2.8 MW, 127 m reference turbine as shipped in NREL's ROSCO repository
#          (Examples/Test_Cases/NREL_2p8_127/NREL-2p8-127_Cp_Ct_Cq.txt, Apache-2.0; tuning case
#          Examples/Tune_Cases/NREL2p8.yaml), commit fc11f439.
#   [GS]   The gear stage's paper (/work/shared/seed/): one stage of a 1.5-2 MW gearbox, 500 r/min input at 1.5 MW.
#   [IEC]  IEC 61400-1 ed. 4 (2019).
#   [OURS] a choice of this project, said why.
name: hgrbs-1.5MW
description: >-
  1.5 MW, 70 m upwind three-bladed variable-speed pitch-regulated turbine: the WindPACT 1.5 MW rotor size,
  speed and drivetrain, with the dimensionless rotor performance (Cp, Ct, Cq over tip-speed ratio and pitch)
  of the NREL 2.8-127 reference rotor scaled to the 35 m radius; its gearbox is an upstream stage pair of
  ratio ratio_up followed by the paper's helical stage (z1/z2 = 4).

rated_power:        {value: 1.5e6,  unit: W,        source: "[WP] (1.5 MW) and [GS] (1.5 MW at 500 r/min)"}
rotor_radius:       {value: 35.0,   unit: m,        source: "[WP] TipRad"}
hub_radius:         {value: 1.75,   unit: m,        source: "[WP] HubRad"}
hub_height:         {value: 84.0,   unit: m,        source: "[WP] TowerHt 82.39 + Twr2Shft 1.61"}
number_of_blades:   {value: 3,      unit: "1",      source: "[WP] NumBl"}
rated_rotor_speed:  {value: 20.4627, unit: rpm,     source: "[WP] VS_RtGnSp 1800 rpm / GBRatio 87.965 (20.5 rpm max rotor speed in [WPB])"}
cut_in:             {value: 3.0,    unit: m/s,      source: "[WP]/[R28] v_min 3 m/s"}
cut_out:            {value: 25.0,   unit: m/s,      source: "[WP]/[R28] v_max 25 m/s"}
rho_air:            {value: 1.225,  unit: kg/m3,    source: "[IEC] 6.3 standard air density"}
iec_class:          {value: "IIA",  unit: "1",      source: "[OURS] class II (V_ref 42.5 m/s, V_ave 8.5 m/s), turbulence category A (I_ref 0.16): a 70 m, 1.5 MW rotor on an 84 m tower is a class II/IIIA machine; A is the conservative turbulence category for drivetrain loads"}
v_ref:              {value: 42.5,   unit: m/s,      source: "[IEC] Table 1, class II"}
i_ref:              {value: 0.16,   unit: "1",      source: "[IEC] Table 1, category A"}

# rotor performance: dimensionless, so the table is legitimate at another radius (the same blade shape scaled)
rotor_performance:
  file: rotor/NREL-2p8-127_Cp_Ct_Cq.txt
  source: "[R28] Cp, Ct, Cq on 30 tip-speed ratios (2..12) x 30 pitch angles (-5..30 deg), computed by NREL for the 63.5 m rotor; used at R = 35 m (scaled radius, Reynolds-number effects neglected)"
  original_radius: {value: 63.5, unit: m, source: "[R28] 127 m rotor"}

# inertias
hub_inertia:        {value: 2.998e4, unit: kg.m2,   source: "[WP] HubIner"}
blade_mass:         {value: 4230.0, unit: kg,       source: "[WPB] blade mass"}
blade_radius_of_gyration: {value: 0.35, unit: "1",  source: "[OURS] about the shaft, as a fraction of R (an estimate: [WP]'s blade file, the distributed mass, is not among our sources)"}
rotor_inertia:      {value: 1.934e6, unit: kg.m2,   source: "[OURS] estimate: hub_inertia + 3 blade_mass (0.35 R)^2 = 1.934e6"}
generator_inertia:  {value: 56.442, unit: kg.m2,    source: "[WP] GenIner (about the high-speed shaft)"}

# drivetrain
lss_stiffness:      {value: 4.8e8,  unit: N.m/rad,  source: "[WP] DTTorSpr (low-speed-shaft equivalent drivetrain spring)"}
lss_damping:        {value: 1.4e6,  unit: N.m.s/rad, source: "[WP] DTTorDmp"}
stage_input_speed_rated: {value: 500.0, unit: rpm,  source: "[GS] the stage's input speed at 1.5 MW"}
ratio_up:           {value: 24.4347, unit: "1",     source: "[OURS] stage_input_speed_rated / rated_rotor_speed = 500 / 20.4627 (the upstream stages, rotor to the gear stage input; the whole gearbox ratio is 4 x 24.43 = 97.7 against [WP]'s 87.965, the generator at 2000 rpm rated)"}
eta_up:             {value: 0.98,   unit: "1",      source: "[OURS] the upstream (planetary) stages, ~1 % loss per stage ([WP] models the gearbox lossless, GBoxEff 100 %)"}
generator_efficiency: {value: 0.95, unit: "1",      source: "[WP] GenEff 95 %"}
generator_torque_lag: {value: 0.02, unit: s,        source: "[OURS] first-order lag of the converter's torque control (a few electrical periods; ROSCO assumes an ideal torque actuator)"}

# actuator limits used by the controller tuning
max_pitch_rate:     {value: 0.1745, unit: rad/s,    source: "[R28] NREL2p8.yaml max_pitch_rate (10 deg/s)"}
max_torque_rate:    {value: 1.5e4,  unit: N.m/s,    source: "[OURS] about twice the rated generator torque per second (rated 7.54 kN.m at 2000 rpm)"}
bld_edgewise_freq:  {value: 11.69,  unit: rad/s,    source: "[WPB] first edgewise frequency 1.861 Hz"}
bld_flapwise_freq:  {value: 7.747,  unit: rad/s,    source: "[WPB] first flapwise frequency 1.233 Hz"}

# ROSCO tuning (rosco.toolbox Controller): the NREL2p8.yaml case's choices where they fit this turbine
controller:
  source: "[R28] NREL2p8.yaml controller_params, except where said"
  LoggingLevel: 0          # "[OURS] no .dbg files by default (writing them costs ~0.26 ms a call); the FMU's logging_level asks for them"
  zeta_pc: 1.0
  omega_pc: 0.2
  zeta_vs: 0.7
  omega_vs: 0.2
  VS_ControlMode: 2        # "[OURS] WSE-tracked TSR (ROSCO's 2); NREL2p8 uses 3 (power-based region 3): we hold constant torque above rated"
  PC_ControlMode: 1
  WE_Mode: 2
  PS_Mode: 0               # "[OURS] no peak shaving: the checks compare steady operation with rosco.toolbox.sim"
  SS_Mode: 1
  min_pitch: 0.0
  max_pitch: 1.57
  max_torque_factor: 1.1
  DISCON: {Ext_Interface: 0}   # "[OURS] the standard Bladed avrSWAP interface (no OpenFAST extended records)"
  DT: 0.01                 # "[OURS] DISCON sample time 10 ms: the controller's own rate, served at any communication step that divides it"
