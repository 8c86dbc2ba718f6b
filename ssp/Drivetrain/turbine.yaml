# The reference turbine around the gear stage: defined once, here.  Every value has its source.
# Read by hgrbs_tools.turbine.definition (python -m hgrbs_tools.turbine.definition regenerates everything derived from it:
# ssp/Drivetrain/rosco/tuning.yaml, DISCON.IN and Cp_Ct_Cq.txt; docs/turbine.md says what the turbine is).
#
# Sources:
#   [WP]   WindPACT 1.5 MW reference turbine, FAST v7 model by J. Rinker (2016), WISDEM/Ref_Turbines,
#          WindPACT/fast_input_files/v7/WindPACT_1.5MW/WindPACT_1.5MW.fst; Rinker & Dykes, "WindPACT
#          Reference Wind Turbines", NREL/TP-5000-67667 (2018).
#   [WPF]  The same FAST model's v8 files in WISDEM/Ref_Turbines (commit 8c840f5a505eedeeed213342a8ed2e1e028ad7ce):
#          WindPACT/fast_input_files/v8/WP_1.5MW/WP_1.5MW_Blade.dat (the distributed blade mass BMassDen over
#          BlFract, 21 stations) and WP_1.5MW_ElastoDyn.dat (TipRad 35, HubRad 1.75, HubIner 29980).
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
wind_shear:         {value: 0.2,    unit: "1",      source: "[IEC] 6.3.2.2 normal wind profile: power law, exponent 0.2 (the mean wind over the rotor disc for the rotor-effective wind)"}
i_ref:              {value: 0.16,   unit: "1",      source: "[IEC] Table 1, category A"}

# rotor performance: dimensionless, so the table is legitimate at another radius (the same blade shape scaled)
rotor_performance:
  file: rotor/NREL-2p8-127_Cp_Ct_Cq.txt
  source: "[R28] Cp, Ct, Cq on 30 tip-speed ratios (2..12) x 30 pitch angles (-5..30 deg), computed by NREL for the 63.5 m rotor; used at R = 35 m (scaled radius, Reynolds-number effects neglected)"
  original_radius: {value: 63.5, unit: m, source: "[R28] 127 m rotor"}
  # the table continued past 30 deg of pitch (to 89 deg) and below a tip-speed ratio of 2 (to 0.97) by the same
  # rotor's blade-element momentum surface (hgrbs_tools.turbine.bem: WISDEM's CCBlade on [R28]'s blade and polars,
  # rosco.toolbox's settings); NREL's numbers kept wherever NREL gives one (definition.extended_performance)
  extension:
    file: rotor/NREL-2p8-127_BEM_Cp_Ct.csv
    source: "[R28] OpenFAST model's NREL-2p8-127_AeroDyn15_blade.dat, Airfoils/*Polar*.dat and ElastoDyn radii, cone and tilt (commit fc11f439), through WISDEM's CCBlade: it reproduces NREL's table to 0.0075 rms in Cp (0.0064 at the 30 deg edge)"

# inertias
hub_inertia:        {value: 2.998e4, unit: kg.m2,   source: "[WP] HubIner"}
blade_mass:         {value: 4326.6, unit: kg,       source: "[WPF] the blade file's BMassDen integrated over the span HubRad..TipRad (linear between stations; [WPB] quotes 4230 kg)"}
blade_radius_of_gyration: {value: 0.42882, unit: "1", source: "[WPF] sqrt(integral m r^2 dr / blade_mass) / R about the shaft, r from the rotor axis (HubRad + BlFract (TipRad - HubRad))"}
rotor_inertia:      {value: 2.9538e6, unit: kg.m2,  source: "[WPF] hub_inertia + 3 integral m r^2 dr = 29980 + 3 x 974611 (the project's earlier estimate, 1.934e6 with the radius of gyration guessed at 0.35 R, is 35 % low: docs/turbine.md gives the overspeed at both)"}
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
  # the pitch loop, scheduled with the wind (rosco.toolbox's U_pc / omega_pc / zeta_pc lists, sigma interpolation,
  # as its IEA15MW_MultiOmega tuning case): "[OURS] measured in class-A turbulence with rosco.toolbox.sim.Sim over
  # 6 seeds (docs/turbine.md): NREL2p8's 0.14-0.2 rad/s is slower than this rotor's aerodynamic pole (A = -0.03 to
  # -0.44 1/s, rated to 25 m/s, with WE_Jtot 3.49e6) and its PC_GS_KP turned positive (destabilising) above
  # 21 m/s; with 2 zeta omega >= 0.56 1/s > |A| at every wind the proportional gain keeps its stabilising sign
  # (negative) over the whole schedule.  0.4 rad/s at rated keeps region 2's energy within 2 % of the old
  # tuning's (8 m/s: 0.8 rad/s there gives -3.0 %: a fast loop at rated speed sheds the gusts' power, which
  # the old loop let through as overspeed), 0.8 at 16 and 1.2 at 22 m/s hold the peaks (+9..10 % at 14 and
  # 18 m/s); zeta 0.7, NREL5MW's."
  U_pc: [12.0, 16.0, 22.0]
  omega_pc: [0.4, 0.8, 1.2]
  zeta_pc: [0.7, 0.7, 0.7]
  interp_type: sigma
  zeta_vs: 0.7
  omega_vs: 0.2
  VS_ControlMode: 2        # "[OURS] WSE-tracked TSR (ROSCO's 2); NREL2p8 uses 3 (power-based region 3): we hold constant torque above rated"
  PC_ControlMode: 1
  WE_Mode: 2
  PS_Mode: 1               # "[R28] peak shaving, as NREL2p8.yaml and NREL5MW.yaml (ROSCO's reference tunings): the minimum pitch near rated limits the thrust to ps_percent of its peak; without it the peaks at 14-18 m/s rise to +16..18 % (Sim, 6 seeds)"
  ps_percent: 0.8          # "[R28] NREL2p8.yaml and NREL5MW.yaml ps_percent 0.8"
  SS_Mode: 1
  min_pitch: 0.0
  max_pitch: 1.57
  max_torque_factor: 1.1
  # the safety system: ROSCO's own shutdown (SD_*), tripped by the generator speed.  "[OURS] the DTU Wind Energy
  # controller's overspeed limit, +25 % of rated (overspeed_trip: SD_MaxGenSpd 1.25 x 209.44 rad/s), on the generator speed
  # low-passed at 3.14 rad/s (0.5 Hz: above the rotor's gust response, below the drivetrain's 4.9 Hz torsional
  # mode; ROSCO's default 0.42 rad/s would let a gust's peak through for ~2 s); then one stage to the end of the
  # record: the blades feather at the actuator's 10 deg/s (max_pitch_rate) and the generator torque ramps down
  # at ROSCO's default 750 N.m/s (rated torque to 0 in 10 s, braking while the blades feather).  Armed from
  # 30 s (SD_TimeActivate): a simulation's start (rosco.toolbox.sim.Sim starts with no generator torque) is
  # not the turbine's, and the design load cases discard their first 30 s (hgrbs_tools.loads.dlc)."
  SD_Mode: 1
  overspeed_trip: 0.25     # "[OURS] the trip, as a fraction over rated speed (the DTU controller's +25 %): written once here; DISCON.IN's SD_MaxGenSpd = (1 + it) x rated generator speed (definition.tuning_yaml), hgrbs dlc's flags compare each record's peak with it"
  DISCON: {Ext_Interface: 0, SD_TimeActivate: 30.0, SD_EnableGenSpeed: 1, SD_GenSpdCornerFreq: 3.1416,
           SD_Method: 1, SD_Stage_N: 1, SD_StageTime: [10000.0], SD_MaxPitchRate: [0.1745], SD_MaxTorqueRate: [750.0]}
  # "[OURS] Ext_Interface 0: the standard Bladed avrSWAP interface (no OpenFAST extended records)"
  DT: 0.01                 # "[OURS] DISCON sample time 10 ms: the controller's own rate, served at any communication step that divides it"
