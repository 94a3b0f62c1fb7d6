//! PX4's parameters: every one the SITL startup sets for the SIH quad
//! (ROMFS/px4fmu_common/init.d-posix/rcS, the airframe
//! init.d-posix/airframes/10040_sihsim_quadx and the init.d/rc.mc_defaults
//! it sources), those SITL scripts commonly set, and those the emulator
//! models, with PX4's types (every parameter is an int32 or a float) and
//! firmware defaults (the modules' `*_params.c` and `module.yaml`);
//! [`SITL_STARTUP`] then sets what the startup scripts set, as PX4 SITL
//! boots.

use crate::emulator::params::param_table;

param_table! {
    /// PX4's parameter table.
    Px4Table {
        MAV_SYS_ID: INT32 = 1,
        MAV_TYPE: INT32 = 0,
        SYS_AUTOSTART: INT32 = 0,
        SYS_AUTOCONFIG: INT32 = 0,
        SYS_MC_EST_GROUP: INT32 = 2,
        // Mission, position control (m, m/s, m/s/s).
        MIS_TAKEOFF_ALT: FLOAT = 2.5,
        MPC_XY_CRUISE: FLOAT = 5.0,
        MPC_XY_VEL_MAX: FLOAT = 12.0,
        MPC_ACC_HOR: FLOAT = 3.0,
        MPC_Z_VEL_MAX_UP: FLOAT = 3.0,
        MPC_Z_VEL_MAX_DN: FLOAT = 1.5,
        MPC_TKO_SPEED: FLOAT = 1.5,
        MPC_LAND_SPEED: FLOAT = 0.7,
        MC_ORBIT_RAD_MAX: FLOAT = 1000.0,
        MC_AT_EN: INT32 = 0,
        // Navigator, RTL.
        RTL_RETURN_ALT: FLOAT = 60.0,
        RTL_DESCEND_ALT: FLOAT = 30.0,
        NAV_LOITER_RAD: FLOAT = 80.0,
        NAV_ACC_RAD: FLOAT = 10.0,
        NAV_DLL_ACT: INT32 = 0,
        NAV_RCL_ACT: INT32 = 2,
        // Commander.
        COM_DISARM_LAND: FLOAT = 2.0,
        COM_DISARM_PRFLT: FLOAT = 10.0,
        COM_OF_LOSS_T: FLOAT = 1.0,
        COM_DL_LOSS_T: FLOAT = 10.0,
        COM_RC_LOSS_T: FLOAT = 0.5,
        COM_OBC_LOSS_T: FLOAT = 5.0,
        COM_RC_IN_MODE: INT32 = 3,
        COM_RCL_EXCEPT: INT32 = 0,
        COM_ARM_WO_GPS: INT32 = 1,
        COM_CPU_MAX: FLOAT = 95.0,
        COM_LOW_BAT_ACT: INT32 = 3,
        CBRK_AIRSPD_CHK: INT32 = 0,
        CBRK_SUPPLY_CHK: INT32 = 0,
        // Battery.
        BAT_LOW_THR: FLOAT = 0.15,
        BAT_CRIT_THR: FLOAT = 0.07,
        BAT_EMERGEN_THR: FLOAT = 0.05,
        BAT1_CAPACITY: FLOAT = -1.0,
        BAT1_N_CELLS: INT32 = 0,
        // The geofence (src/modules/navigator/geofence_params.c).
        GF_ACTION: INT32 = 2,
        GF_ALTMODE: INT32 = 0,
        GF_SOURCE: INT32 = 0,
        GF_COUNT: INT32 = -1,
        GF_MAX_HOR_DIST: FLOAT = 0.0,
        GF_MAX_VER_DIST: FLOAT = 0.0,
        GF_PREDICT: INT32 = 0,
        // Estimator and sensors.
        EKF2_REQ_GPS_H: FLOAT = 10.0,
        EKF2_MULTI_IMU: INT32 = 0,
        EKF2_MULTI_MAG: INT32 = 0,
        EKF2_RNG_FOG: FLOAT = 3.0,
        EKF2_DRAG_CTRL: INT32 = 0,
        EKF2_MCOEF: FLOAT = 0.15,
        EKF2_BCOEF_X: FLOAT = 100.0,
        EKF2_BCOEF_Y: FLOAT = 100.0,
        SENS_IMU_MODE: INT32 = 1,
        SENS_MAG_MODE: INT32 = 1,
        SENS_BOARD_X_OFF: FLOAT = 0.0,
        SENS_DPRES_OFF: FLOAT = 0.0,
        SENS_EN_GPSSIM: INT32 = 0,
        SENS_EN_BAROSIM: INT32 = 0,
        SENS_EN_MAGSIM: INT32 = 0,
        SENS_GNSS0_DELAY: FLOAT = 0.0,
        SENS_GNSS1_DELAY: FLOAT = 0.0,
        GPS_UBX_DYNMODEL: INT32 = 7,
        IMU_GYRO_FFT_EN: INT32 = 0,
        IMU_GYRO_RATEMAX: INT32 = 400,
        IMU_INTEG_RATE: INT32 = 200,
        CAL_ACC0_ID: INT32 = 0,
        CAL_GYRO0_ID: INT32 = 0,
        CAL_ACC1_ID: INT32 = 0,
        CAL_GYRO1_ID: INT32 = 0,
        CAL_ACC2_ID: INT32 = 0,
        CAL_GYRO2_ID: INT32 = 0,
        CAL_MAG0_ID: INT32 = 0,
        CAL_MAG1_ID: INT32 = 0,
        // Control allocation and outputs of the quad X.
        CA_ROTOR_COUNT: INT32 = 0,
        CA_ROTOR0_PX: FLOAT = 0.0,
        CA_ROTOR0_PY: FLOAT = 0.0,
        CA_ROTOR0_KM: FLOAT = 0.05,
        CA_ROTOR1_PX: FLOAT = 0.0,
        CA_ROTOR1_PY: FLOAT = 0.0,
        CA_ROTOR1_KM: FLOAT = 0.05,
        CA_ROTOR2_PX: FLOAT = 0.0,
        CA_ROTOR2_PY: FLOAT = 0.0,
        CA_ROTOR2_KM: FLOAT = 0.05,
        CA_ROTOR3_PX: FLOAT = 0.0,
        CA_ROTOR3_PY: FLOAT = 0.0,
        CA_ROTOR3_KM: FLOAT = 0.05,
        PWM_MAIN_FUNC1: INT32 = 0,
        PWM_MAIN_FUNC2: INT32 = 0,
        PWM_MAIN_FUNC3: INT32 = 0,
        PWM_MAIN_FUNC4: INT32 = 0,
        // The SIH simulator (src/modules/simulation/simulator_sih).
        SIH_VEHICLE_TYPE: INT32 = 0,
        // Logging and camera trigger.
        SDLOG_MODE: INT32 = 0,
        SDLOG_PROFILE: INT32 = 1,
        SDLOG_DIRS_MAX: INT32 = 0,
        TRIG_INTERFACE: INT32 = 4,
    }
}

/// What PX4 SITL's startup sets for the SIH quad (ROMFS/px4fmu_common/
/// init.d-posix/rcS on a first boot and its `param set-default`s, then
/// airframes/10040_sihsim_quadx and the init.d/rc.mc_defaults it sources),
/// in the order they run; the instance's MAV_SYS_ID is set apart.
pub const SITL_STARTUP: &str = "\
SYS_AUTOSTART 10040
CAL_ACC0_ID 1310988
CAL_GYRO0_ID 1310988
CAL_ACC1_ID 1310996
CAL_GYRO1_ID 1310996
CAL_ACC2_ID 1311004
CAL_GYRO2_ID 1311004
CAL_MAG0_ID 197388
CAL_MAG1_ID 197644
SENS_BOARD_X_OFF 0.000001
SENS_DPRES_OFF 0.001
BAT1_N_CELLS 4
CBRK_AIRSPD_CHK 0
CBRK_SUPPLY_CHK 894281
COM_CPU_MAX -1
COM_RC_IN_MODE 1
EKF2_REQ_GPS_H 0.5
EKF2_MULTI_IMU 3
SENS_IMU_MODE 0
EKF2_MULTI_MAG 2
SENS_MAG_MODE 0
IMU_GYRO_FFT_EN 1
MC_AT_EN 1
SDLOG_MODE 1
SDLOG_PROFILE 131
SDLOG_DIRS_MAX 7
TRIG_INTERFACE 3
MAV_TYPE 2
IMU_GYRO_RATEMAX 800
NAV_ACC_RAD 2
RTL_RETURN_ALT 30
RTL_DESCEND_ALT 10
GPS_UBX_DYNMODEL 6
EKF2_RNG_FOG 1.0
SENS_EN_GPSSIM 1
SENS_EN_BAROSIM 1
SENS_EN_MAGSIM 1
CA_ROTOR_COUNT 4
CA_ROTOR0_PX 1
CA_ROTOR0_PY 1
CA_ROTOR1_PX -1
CA_ROTOR1_PY -1
CA_ROTOR2_PX 1
CA_ROTOR2_PY -1
CA_ROTOR2_KM -0.05
CA_ROTOR3_PX -1
CA_ROTOR3_PY 1
CA_ROTOR3_KM -0.05
PWM_MAIN_FUNC1 101
PWM_MAIN_FUNC2 102
PWM_MAIN_FUNC3 103
PWM_MAIN_FUNC4 104
SENS_GNSS0_DELAY 0
SENS_GNSS1_DELAY 0
EKF2_DRAG_CTRL 1
EKF2_MCOEF 1.0
EKF2_BCOEF_X 0.0
EKF2_BCOEF_Y 0.0
SIH_VEHICLE_TYPE 0
SYS_AUTOCONFIG 0
IMU_INTEG_RATE 250
";

/// Names SITL scripts commonly set, besides those of [`SITL_STARTUP`].
pub const SCRIPT_NAMES: &[&str] = &[
    "MAV_SYS_ID",
    "MIS_TAKEOFF_ALT",
    "MPC_XY_CRUISE",
    "MPC_XY_VEL_MAX",
    "RTL_RETURN_ALT",
    "NAV_DLL_ACT",
    "NAV_RCL_ACT",
    "COM_ARM_WO_GPS",
    "COM_RCL_EXCEPT",
    "COM_LOW_BAT_ACT",
    "COM_DISARM_LAND",
    "CBRK_SUPPLY_CHK",
    "BAT1_CAPACITY",
    "GF_ACTION",
    "GF_MAX_HOR_DIST",
    "GF_MAX_VER_DIST",
];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::emulator::params::{check_table, kind, Key, Params, Table};

    #[test]
    fn every_name_the_sitl_startup_and_scripts_set_is_a_parameter() {
        check_table::<Px4Table>(SITL_STARTUP, SCRIPT_NAMES);
        for d in Px4Table::defs() {
            // PX4 has int32 and float parameters only.
            assert!(d.kind == kind::INT32 || d.kind == kind::FLOAT, "{}", d.name);
        }
    }

    #[test]
    fn defaults_and_startup_values_are_px4s() {
        let fresh = Params::<Px4Table>::new();
        let at = |k: Key<Px4Table>| fresh.at(k.index()).unwrap();
        assert_eq!(
            (at(MAV_SYS_ID).value, at(MAV_SYS_ID).kind),
            (1.0, kind::INT32)
        );
        assert_eq!(
            (at(RTL_RETURN_ALT).value, at(RTL_RETURN_ALT).kind),
            (60.0, kind::FLOAT)
        );
        assert_eq!(
            (at(MIS_TAKEOFF_ALT).value, at(MIS_TAKEOFF_ALT).kind),
            (2.5, kind::FLOAT)
        );
        let mut p = fresh.clone();
        p.load_defaults(SITL_STARTUP);
        // rc.mc_defaults: return at 30 m, descend at 10 m, 2 m acceptance.
        assert_eq!(p.get(RTL_RETURN_ALT), 30.0);
        assert_eq!(p.get(RTL_DESCEND_ALT), 10.0);
        assert_eq!(p.get(NAV_ACC_RAD), 2.0);
        assert_eq!(p.get(SYS_AUTOSTART), 10040.0);
        assert_eq!(p.get(CBRK_SUPPLY_CHK), 894281.0);
        assert_eq!(p.get(CA_ROTOR_COUNT), 4.0);
    }
}
