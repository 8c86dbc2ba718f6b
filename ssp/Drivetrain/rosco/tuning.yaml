# rosco.toolbox tuning input of the hgrbs reference turbine: written by python -m hgrbs_tools.turbine.definition from ssp/Drivetrain/turbine.yaml (edit that file, not this one)
path_params:
  FAST_InputFile: none (turbine.yaml; no OpenFAST model)
  FAST_directory: .
  rotor_performance_filename: Cp_Ct_Cq.txt
turbine_params:
  rotor_inertia: 2953800.0
  rated_rotor_speed: 2.142848933087062
  v_min: 3.0
  v_rated: 11.9719
  v_max: 25.0
  max_pitch_rate: 0.1745
  max_torque_rate: 15000.0
  rated_power: 1500000.0
  bld_edgewise_freq: 11.69
  bld_flapwise_freq: 7.747
  TSR_operational: 0
controller_params:
  LoggingLevel: 0
  U_pc:
  - 12.0
  - 16.0
  - 22.0
  omega_pc:
  - 0.4
  - 0.8
  - 1.2
  zeta_pc:
  - 0.7
  - 0.7
  - 0.7
  interp_type: sigma
  zeta_vs: 0.7
  omega_vs: 0.2
  VS_ControlMode: 2
  PC_ControlMode: 1
  WE_Mode: 2
  PS_Mode: 1
  ps_percent: 0.8
  SS_Mode: 1
  min_pitch: 0.0
  max_pitch: 1.57
  max_torque_factor: 1.1
  SD_Mode: 1
  DISCON:
    Ext_Interface: 0
    SD_TimeActivate: 30.0
    SD_EnableGenSpeed: 1
    SD_GenSpdCornerFreq: 3.1416
    SD_Method: 1
    SD_Stage_N: 1
    SD_StageTime:
    - 10000.0
    SD_MaxPitchRate:
    - 0.1745
    SD_MaxTorqueRate:
    - 750.0
    SD_MaxGenSpd: 261.7994
