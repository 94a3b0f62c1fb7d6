//! ArduCopter's parameters: every one SITL's defaults file sets, those SITL
//! scripts commonly set, and those the emulator models, with ArduCopter's
//! types (AP_Int8 INT8, AP_Int16 INT16, AP_Int32 INT32, AP_Float FLOAT) and
//! firmware defaults (ArduCopter/Parameters.cpp, config.h and the
//! libraries' `var_info` tables); [`SITL_DEFAULTS`] then sets what
//! sim_vehicle.py's defaults file sets, as SITL loads it at boot.

use crate::emulator::params::{param_table, ArduPilotFence, Key};

param_table! {
    /// ArduCopter's parameter table.
    Copter {
        SYSID_THISMAV: INT16 = 1,
        SYSID_MYGCS: INT16 = 255,
        FRAME_CLASS: INT8 = 0,
        FRAME_TYPE: INT8 = 1,
        ARMING_CHECK: INT32 = 1,
        DISARM_DELAY: INT8 = 10,
        ANGLE_MAX: INT16 = 3000,
        WP_YAW_BEHAVIOR: INT8 = 2,
        LOG_BITMASK: INT32 = 176126,
        AHRS_EKF_TYPE: INT8 = 3,
        EK2_ENABLE: INT8 = 0,
        EK3_ENABLE: INT8 = 1,
        // AC_WPNav (cm, cm/s, cm/s/s).
        WPNAV_SPEED: FLOAT = 1000.0,
        WPNAV_SPEED_UP: FLOAT = 250.0,
        WPNAV_SPEED_DN: FLOAT = 150.0,
        WPNAV_ACCEL: FLOAT = 250.0,
        WPNAV_ACCEL_Z: FLOAT = 100.0,
        WPNAV_RADIUS: FLOAT = 200.0,
        // AC_Circle.
        CIRCLE_RADIUS: FLOAT = 1000.0,
        CIRCLE_RATE: FLOAT = 20.0,
        CIRCLE_OPTIONS: INT16 = 1,
        // ModeRTL.
        RTL_ALT: INT32 = 1500,
        RTL_ALT_FINAL: INT32 = 0,
        RTL_ALT_TYPE: INT8 = 0,
        RTL_CLIMB_MIN: INT16 = 0,
        RTL_CONE_SLOPE: FLOAT = 3.0,
        RTL_LOIT_TIME: INT32 = 5000,
        RTL_OPTIONS: INT32 = 0,
        RTL_SPEED: INT16 = 0,
        LAND_SPEED: INT16 = 50,
        LAND_SPEED_HIGH: INT16 = 0,
        LAND_ALT_LOW: INT16 = 1000,
        PILOT_SPEED_UP: INT16 = 250,
        PILOT_SPEED_DN: INT16 = 0,
        PILOT_ACCEL_Z: INT16 = 250,
        PILOT_TKOFF_ALT: FLOAT = 0.0,
        GUID_TIMEOUT: FLOAT = 3.0,
        GUID_OPTIONS: INT32 = 0,
        // Failsafes.
        FS_THR_ENABLE: INT8 = 1,
        FS_THR_VALUE: INT16 = 975,
        FS_GCS_ENABLE: INT8 = 0,
        FS_GCS_TIMEOUT: FLOAT = 5.0,
        FS_EKF_ACTION: INT8 = 1,
        FS_EKF_THRESH: FLOAT = 0.8,
        FS_CRASH_CHECK: INT8 = 1,
        FS_OPTIONS: INT32 = 0,
        // AP_BattMonitor (libraries/AP_BattMonitor/AP_BattMonitor_Params.cpp).
        BATT_MONITOR: INT8 = 0,
        BATT_CAPACITY: INT32 = 3300,
        BATT_LOW_VOLT: FLOAT = 10.5,
        BATT_CRT_VOLT: FLOAT = 0.0,
        BATT_LOW_MAH: FLOAT = 0.0,
        BATT_CRT_MAH: FLOAT = 0.0,
        BATT_LOW_TIMER: INT8 = 10,
        BATT_FS_LOW_ACT: INT8 = 0,
        BATT_FS_CRT_ACT: INT8 = 0,
        BATT_ARM_VOLT: FLOAT = 0.0,
        BATT_ARM_MAH: INT32 = 0,
        BATT_OPTIONS: INT32 = 0,
        // AC_Fence's parameters and ArduCopter's defaults
        // (libraries/AC_Fence/AC_Fence.cpp).
        FENCE_ENABLE: INT8 = 0,
        FENCE_TYPE: INT8 = 7,
        FENCE_ACTION: INT8 = 1,
        FENCE_ALT_MAX: FLOAT = 100.0,
        FENCE_ALT_MIN: FLOAT = -10.0,
        FENCE_RADIUS: FLOAT = 300.0,
        FENCE_MARGIN: FLOAT = 2.0,
        FENCE_TOTAL: INT8 = 0,
        FENCE_OPTIONS: INT16 = 0,
        FENCE_AUTOENABLE: INT8 = 0,
        // Stream rates of SERIAL0 in Hz, per ArduPilot stream group;
        // 0 on SITL's first port, so nothing streams until asked.
        SR0_EXT_STAT: INT16 = 0,
        SR0_POSITION: INT16 = 0,
        SR0_EXTRA1: INT16 = 0,
        SR0_EXTRA2: INT16 = 0,
        SR0_EXTRA3: INT16 = 0,
        // AP_Motors.
        MOT_THST_EXPO: FLOAT = 0.65,
        MOT_THST_HOVER: FLOAT = 0.35,
        MOT_HOVER_LEARN: INT8 = 2,
        MOT_SPIN_ARM: FLOAT = 0.10,
        MOT_SPIN_MIN: FLOAT = 0.15,
        MOT_SPIN_MAX: FLOAT = 0.95,
        MOT_BAT_VOLT_MIN: FLOAT = 0.0,
        MOT_BAT_VOLT_MAX: FLOAT = 0.0,
        ATC_RAT_YAW_P: FLOAT = 0.18,
        ATC_RAT_YAW_I: FLOAT = 0.018,
        // AP_Airspeed (SITL's board default pin).
        ARSPD_PIN: INT8 = 1,
        ARSPD_BUS: INT8 = 1,
        // Calibration: compass offsets, accelerometer offsets and scales.
        COMPASS_OFS_X: FLOAT = 0.0,
        COMPASS_OFS_Y: FLOAT = 0.0,
        COMPASS_OFS_Z: FLOAT = 0.0,
        COMPASS_OFS2_X: FLOAT = 0.0,
        COMPASS_OFS2_Y: FLOAT = 0.0,
        COMPASS_OFS2_Z: FLOAT = 0.0,
        COMPASS_OFS3_X: FLOAT = 0.0,
        COMPASS_OFS3_Y: FLOAT = 0.0,
        COMPASS_OFS3_Z: FLOAT = 0.0,
        INS_ACCOFFS_X: FLOAT = 0.0,
        INS_ACCOFFS_Y: FLOAT = 0.0,
        INS_ACCOFFS_Z: FLOAT = 0.0,
        INS_ACCSCAL_X: FLOAT = 1.0,
        INS_ACCSCAL_Y: FLOAT = 1.0,
        INS_ACCSCAL_Z: FLOAT = 1.0,
        INS_ACC2OFFS_X: FLOAT = 0.0,
        INS_ACC2OFFS_Y: FLOAT = 0.0,
        INS_ACC2OFFS_Z: FLOAT = 0.0,
        INS_ACC2SCAL_X: FLOAT = 1.0,
        INS_ACC2SCAL_Y: FLOAT = 1.0,
        INS_ACC2SCAL_Z: FLOAT = 1.0,
        INS_ACC3OFFS_X: FLOAT = 0.0,
        INS_ACC3OFFS_Y: FLOAT = 0.0,
        INS_ACC3OFFS_Z: FLOAT = 0.0,
        INS_ACC3SCAL_X: FLOAT = 1.0,
        INS_ACC3SCAL_Y: FLOAT = 1.0,
        INS_ACC3SCAL_Z: FLOAT = 1.0,
        INS_GYR_CAL: INT8 = 1,
        // RC input (RC_Channel: MIN 1100, TRIM 1500, MAX 1900).
        RC1_MIN: INT16 = 1100,
        RC1_TRIM: INT16 = 1500,
        RC1_MAX: INT16 = 1900,
        RC2_MIN: INT16 = 1100,
        RC2_TRIM: INT16 = 1500,
        RC2_MAX: INT16 = 1900,
        RC3_MIN: INT16 = 1100,
        RC3_TRIM: INT16 = 1500,
        RC3_MAX: INT16 = 1900,
        RC4_MIN: INT16 = 1100,
        RC4_TRIM: INT16 = 1500,
        RC4_MAX: INT16 = 1900,
        RC5_MIN: INT16 = 1100,
        RC5_TRIM: INT16 = 1500,
        RC5_MAX: INT16 = 1900,
        RC6_MIN: INT16 = 1100,
        RC6_TRIM: INT16 = 1500,
        RC6_MAX: INT16 = 1900,
        RC7_MIN: INT16 = 1100,
        RC7_TRIM: INT16 = 1500,
        RC7_MAX: INT16 = 1900,
        RC7_OPTION: INT16 = 0,
        RC8_MIN: INT16 = 1100,
        RC8_TRIM: INT16 = 1500,
        RC8_MAX: INT16 = 1900,
        // Flight modes of the mode switch (all STABILIZE by default).
        FLTMODE1: INT8 = 0,
        FLTMODE2: INT8 = 0,
        FLTMODE3: INT8 = 0,
        FLTMODE4: INT8 = 0,
        FLTMODE5: INT8 = 0,
        FLTMODE6: INT8 = 0,
        FLTMODE_CH: INT8 = 5,
        // The simulation (libraries/SITL/SITL.cpp).
        SIM_BARO_RND: FLOAT = 0.2,
        SIM_WIND_SPD: FLOAT = 0.0,
        SIM_WIND_DIR: FLOAT = 180.0,
    }
}

impl ArduPilotFence for Copter {
    const FENCE_TYPE: Key<Self> = FENCE_TYPE;
    const FENCE_ALT_MAX: Key<Self> = FENCE_ALT_MAX;
    const FENCE_RADIUS: Key<Self> = FENCE_RADIUS;
    const FENCE_OPTIONS: Key<Self> = FENCE_OPTIONS;
}

/// What sim_vehicle.py's defaults file for ArduCopter's "+" and "quad"
/// frames, Tools/autotest/default_params/copter.parm, sets (names and
/// values as the file has them; Tools/autotest/pysim/vehicleinfo.py names
/// the file), loaded over the firmware defaults at boot.
pub const SITL_DEFAULTS: &str = "\
FRAME_TYPE 0
FS_THR_ENABLE 1
ARSPD_PIN 1
ARSPD_BUS 2
ATC_RAT_YAW_P 0.09
ATC_RAT_YAW_I 0.009
BATT_MONITOR 4
COMPASS_OFS_X 5
COMPASS_OFS_Y 13
COMPASS_OFS_Z -18
COMPASS_OFS2_X 5
COMPASS_OFS2_Y 13
COMPASS_OFS2_Z -18
COMPASS_OFS3_X 5
COMPASS_OFS3_Y 13
COMPASS_OFS3_Z -18
FENCE_RADIUS 150
FRAME_CLASS 1
RC1_MAX 2000
RC1_MIN 1000
RC1_TRIM 1500
RC2_MAX 2000
RC2_MIN 1000
RC2_TRIM 1500
RC3_MAX 2000
RC3_MIN 1000
RC3_TRIM 1500
RC4_MAX 2000
RC4_MIN 1000
RC4_TRIM 1500
RC5_MAX 2000
RC5_MIN 1000
RC5_TRIM 1500
RC6_MAX 2000
RC6_MIN 1000
RC6_TRIM 1500
RC7_MAX 2000
RC7_MIN 1000
RC7_OPTION 7
RC7_TRIM 1500
RC8_MAX 2000
RC8_MIN 1000
RC8_TRIM 1500
FLTMODE1 7
FLTMODE2 9
FLTMODE3 6
FLTMODE4 3
FLTMODE5 5
FLTMODE6 0
SIM_BARO_RND 0
INS_ACCOFFS_X 0.001
INS_ACCOFFS_Y 0.001
INS_ACCOFFS_Z 0.001
INS_ACCSCAL_X 1.001
INS_ACCSCAL_Y 1.001
INS_ACCSCAL_Z 1.001
INS_ACC2OFFS_X 0.001
INS_ACC2OFFS_Y 0.001
INS_ACC2OFFS_Z 0.001
INS_ACC2SCAL_X 1.001
INS_ACC2SCAL_Y 1.001
INS_ACC2SCAL_Z 1.001
INS_ACC3OFFS_X 0.000
INS_ACC3OFFS_Y 0.000
INS_ACC3OFFS_Z 0.000
INS_ACC3SCAL_X 1.000
INS_ACC3SCAL_Y 1.000
INS_ACC3SCAL_Z 1.000
MOT_THST_EXPO 0.65
MOT_THST_HOVER 0.39
MOT_BAT_VOLT_MIN 9.6
MOT_BAT_VOLT_MAX 12.8
";

/// Names SITL scripts commonly set, besides those of [`SITL_DEFAULTS`].
pub const SCRIPT_NAMES: &[&str] = &[
    "ARMING_CHECK",
    "SYSID_THISMAV",
    "SYSID_MYGCS",
    "FRAME_CLASS",
    "FRAME_TYPE",
    "BATT_MONITOR",
    "BATT_CAPACITY",
    "BATT_LOW_VOLT",
    "BATT_CRT_VOLT",
    "BATT_LOW_MAH",
    "BATT_CRT_MAH",
    "BATT_FS_LOW_ACT",
    "BATT_FS_CRT_ACT",
    "FS_THR_ENABLE",
    "FS_GCS_ENABLE",
    "FS_EKF_ACTION",
    "FS_OPTIONS",
    "RTL_ALT",
    "RTL_ALT_FINAL",
    "RTL_LOIT_TIME",
    "RTL_SPEED",
    "WPNAV_SPEED",
    "WPNAV_SPEED_UP",
    "WPNAV_SPEED_DN",
    "WPNAV_ACCEL",
    "WPNAV_RADIUS",
    "LAND_SPEED",
    "PILOT_SPEED_UP",
    "DISARM_DELAY",
    "FENCE_ENABLE",
    "FENCE_TYPE",
    "FENCE_ALT_MAX",
    "FENCE_RADIUS",
    "FENCE_ACTION",
    "SIM_WIND_SPD",
    "SIM_WIND_DIR",
    "SR0_POSITION",
    "SR0_EXT_STAT",
    "CIRCLE_RADIUS",
    "CIRCLE_RATE",
    "GUID_TIMEOUT",
    "ANGLE_MAX",
    "LOG_BITMASK",
];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::emulator::params::{check_table, kind, Params};

    #[test]
    fn every_name_sitl_and_its_scripts_set_is_a_parameter() {
        let sr0 = crate::emulator::streams::SR0_PARAMS.map(|(name, _)| name);
        check_table::<Copter>(SITL_DEFAULTS, SCRIPT_NAMES);
        check_table::<Copter>(SITL_DEFAULTS, &sr0);
    }

    #[test]
    fn defaults_and_types_are_arducopters() {
        let fresh = Params::<Copter>::new();
        let at = |k: Key<Copter>| fresh.at(k.index()).unwrap();
        assert_eq!(
            (at(ARMING_CHECK).value, at(ARMING_CHECK).kind),
            (1.0, kind::INT32)
        );
        assert_eq!(
            (at(FRAME_CLASS).value, at(FRAME_CLASS).kind),
            (0.0, kind::INT8)
        );
        assert_eq!(
            (at(FRAME_TYPE).value, at(FRAME_TYPE).kind),
            (1.0, kind::INT8)
        );
        assert_eq!((at(RTL_ALT).value, at(RTL_ALT).kind), (1500.0, kind::INT32));
        assert_eq!(
            (at(WPNAV_SPEED).value, at(WPNAV_SPEED).kind),
            (1000.0, kind::FLOAT)
        );
        assert_eq!(
            (at(SYSID_THISMAV).value, at(SYSID_THISMAV).kind),
            (1.0, kind::INT16)
        );
        assert_eq!(
            (at(BATT_CAPACITY).value, at(BATT_CAPACITY).kind),
            (3300.0, kind::INT32)
        );
        assert_eq!(at(BATT_LOW_MAH).kind, kind::FLOAT);
        assert_eq!(
            (at(FENCE_RADIUS).value, at(FENCE_RADIUS).kind),
            (300.0, kind::FLOAT)
        );
        // copter.parm over them, as SITL boots.
        let mut p = fresh.clone();
        p.load_defaults(SITL_DEFAULTS);
        assert_eq!(p.get(FRAME_CLASS), 1.0);
        assert_eq!(p.get(FRAME_TYPE), 0.0);
        assert_eq!(p.get(FENCE_RADIUS), 150.0);
        assert_eq!(p.get(BATT_MONITOR), 4.0);
        assert_eq!(p.get(MOT_THST_HOVER), 0.39);
    }
}
