//! ArduPlane's parameters: every one SITL's defaults file sets, those SITL
//! scripts commonly set, and those the emulator models, with ArduPlane's
//! types (AP_Int8 INT8, AP_Int16 INT16, AP_Int32 INT32, AP_Float FLOAT) and
//! firmware defaults (ArduPlane/Parameters.cpp, config.h and the
//! libraries' `var_info` tables), the names of ArduPlane 4.5 and later
//! (AIRSPEED_CRUISE, ROLL_LIMIT_DEG, ...); [`SITL_DEFAULTS`] then sets what
//! sim_vehicle.py's defaults file sets, as SITL loads it at boot.

use crate::emulator::params::{param_table, ArduPilotFence, Key};

param_table! {
    /// ArduPlane's parameter table.
    Plane {
        SYSID_THISMAV: INT16 = 1,
        SYSID_MYGCS: INT16 = 255,
        ARMING_CHECK: INT32 = 1,
        LOG_BITMASK: INT32 = 65535,
        AHRS_EKF_TYPE: INT8 = 3,
        EK2_ENABLE: INT8 = 0,
        EK3_ENABLE: INT8 = 1,
        // Speeds and limits (m/s, degrees).
        AIRSPEED_CRUISE: FLOAT = 12.0,
        AIRSPEED_MIN: INT16 = 9,
        AIRSPEED_MAX: INT16 = 22,
        ARSPD_USE: INT8 = 0,
        ROLL_LIMIT_DEG: FLOAT = 45.0,
        PTCH_LIM_MAX_DEG: FLOAT = 20.0,
        PTCH_LIM_MIN_DEG: FLOAT = -25.0,
        PTCH_TRIM_DEG: FLOAT = 0.0,
        TRIM_THROTTLE: INT8 = 45,
        THR_MAX: INT8 = 100,
        THR_MIN: INT8 = 0,
        KFF_RDDRMIX: FLOAT = 0.5,
        ACRO_LOCKING: INT8 = 0,
        TECS_CLMB_MAX: FLOAT = 5.0,
        TECS_SINK_MIN: FLOAT = 2.0,
        TECS_SINK_MAX: FLOAT = 5.0,
        // Navigation.
        WP_LOITER_RAD: INT16 = 60,
        WP_RADIUS: INT16 = 90,
        RTL_RADIUS: INT16 = 0,
        RTL_ALTITUDE: FLOAT = 100.0,
        RTL_AUTOLAND: INT8 = 0,
        TKOFF_ALT: FLOAT = 50.0,
        TKOFF_DIST: FLOAT = 200.0,
        TKOFF_LVL_ALT: FLOAT = 10.0,
        LAND_PITCH_DEG: FLOAT = 0.0,
        LAND_FLARE_SEC: FLOAT = 2.0,
        // AP_L1_Control: NAVL1_LIM_BANK 0 scales every loiter radius by
        // EAS2TAS squared.
        NAVL1_PERIOD: FLOAT = 17.0,
        NAVL1_LIM_BANK: FLOAT = 0.0,
        // Attitude controllers.
        RLL2SRV_TCONST: FLOAT = 0.5,
        RLL2SRV_RMAX: INT16 = 0,
        RLL_RATE_P: FLOAT = 0.08,
        RLL_RATE_I: FLOAT = 0.15,
        RLL_RATE_D: FLOAT = 0.0,
        RLL_RATE_FF: FLOAT = 0.345,
        PTCH2SRV_TCONST: FLOAT = 0.5,
        PTCH2SRV_RMAX_UP: INT16 = 0,
        PTCH2SRV_RMAX_DN: INT16 = 0,
        PTCH2SRV_RLL: FLOAT = 1.0,
        PTCH_RATE_P: FLOAT = 0.04,
        PTCH_RATE_I: FLOAT = 0.15,
        PTCH_RATE_D: FLOAT = 0.0,
        PTCH_RATE_FF: FLOAT = 0.345,
        // Failsafes.
        THR_FAILSAFE: INT8 = 1,
        THR_FS_VALUE: INT16 = 950,
        FS_SHORT_ACTN: INT8 = 0,
        FS_SHORT_TIMEOUT: FLOAT = 1.5,
        FS_LONG_ACTN: INT8 = 0,
        FS_LONG_TIMEOUT: FLOAT = 5.0,
        FS_GCS_ENABL: INT8 = 0,
        // AP_BattMonitor (libraries/AP_BattMonitor/AP_BattMonitor_Params.cpp);
        // BATT_FS_LOW_ACT 0 None, 1 RTL, 2 Land (RTL without a landing
        // sequence).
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
        // AC_Fence's parameters and ArduPlane's defaults
        // (libraries/AC_Fence/AC_Fence.cpp): the polygon fence only, and
        // no mode change out of the fence action until the breach clears
        // (FENCE_OPTIONS bit 0).
        FENCE_ENABLE: INT8 = 0,
        FENCE_TYPE: INT8 = 4,
        FENCE_ACTION: INT8 = 1,
        FENCE_ALT_MAX: FLOAT = 100.0,
        FENCE_ALT_MIN: FLOAT = -10.0,
        FENCE_RADIUS: FLOAT = 300.0,
        FENCE_MARGIN: FLOAT = 2.0,
        FENCE_TOTAL: INT8 = 0,
        FENCE_OPTIONS: INT16 = 1,
        FENCE_AUTOENABLE: INT8 = 0,
        FENCE_RET_RALLY: INT8 = 0,
        FENCE_RET_ALT: INT16 = 0,
        // Stream rates of SERIAL0 in Hz; ArduPlane's default is 1 Hz.
        SR0_EXT_STAT: INT16 = 1,
        SR0_POSITION: INT16 = 1,
        SR0_EXTRA1: INT16 = 1,
        SR0_EXTRA2: INT16 = 1,
        SR0_EXTRA3: INT16 = 1,
        // Calibration: accelerometer offsets and scales.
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
        INS_GYR_CAL: INT8 = 1,
        // RC input and the throttle servo (MIN 1100, TRIM 1500, MAX 1900).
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
        RC8_MIN: INT16 = 1100,
        RC8_TRIM: INT16 = 1500,
        RC8_MAX: INT16 = 1900,
        SERVO3_MIN: INT16 = 1100,
        SERVO3_MAX: INT16 = 1900,
        // Flight modes of the mode switch (ArduPlane/config.h: RTL, RTL,
        // STABILIZE, STABILIZE, MANUAL, MANUAL) on channel 8.
        FLTMODE1: INT8 = 11,
        FLTMODE2: INT8 = 11,
        FLTMODE3: INT8 = 2,
        FLTMODE4: INT8 = 2,
        FLTMODE5: INT8 = 0,
        FLTMODE6: INT8 = 0,
        FLTMODE_CH: INT8 = 8,
        // The simulation (libraries/SITL/SITL.cpp).
        SIM_WIND_SPD: FLOAT = 0.0,
        SIM_WIND_DIR: FLOAT = 180.0,
    }
}

impl ArduPilotFence for Plane {
    const FENCE_TYPE: Key<Self> = FENCE_TYPE;
    const FENCE_ALT_MAX: Key<Self> = FENCE_ALT_MAX;
    const FENCE_RADIUS: Key<Self> = FENCE_RADIUS;
    const FENCE_OPTIONS: Key<Self> = FENCE_OPTIONS;
}

/// What sim_vehicle.py's defaults file for ArduPlane's "plane" frame,
/// Tools/autotest/models/plane.parm, sets (Tools/autotest/pysim/
/// vehicleinfo.py names the file), loaded over the firmware defaults at
/// boot. The file's older names appear as ArduPlane 4.5 renamed them, in
/// their new units: TRIM_ARSPD_CM 2200 as AIRSPEED_CRUISE 22,
/// ARSPD_FBW_MIN and _MAX as AIRSPEED_MIN and _MAX, LIM_ROLL_CD 6500 as
/// ROLL_LIMIT_DEG 65, LIM_PITCH_MAX 2500 and _MIN -2000 as PTCH_LIM_MAX_DEG
/// 25 and PTCH_LIM_MIN_DEG -20, TRIM_PITCH_CD as PTCH_TRIM_DEG,
/// LAND_PITCH_CD 100 as LAND_PITCH_DEG 1.
pub const SITL_DEFAULTS: &str = "\
EK2_ENABLE 1
BATT_MONITOR 4
LOG_BITMASK 65535
AIRSPEED_CRUISE 22
PTCH_TRIM_DEG 0
TRIM_THROTTLE 50
PTCH_LIM_MIN_DEG -20
PTCH_LIM_MAX_DEG 25
ROLL_LIMIT_DEG 65
LAND_PITCH_DEG 1
LAND_FLARE_SEC 3
ARSPD_USE 1
AIRSPEED_MAX 30
AIRSPEED_MIN 10
KFF_RDDRMIX 0.5
THR_MAX 100
RC1_MAX 2000
RC1_MIN 1000
RC1_TRIM 1500
RC2_MAX 2000
RC2_MIN 1000
RC2_TRIM 1500
RC3_MAX 2000
RC3_MIN 1000
SERVO3_MIN 1000
SERVO3_MAX 2000
RC3_TRIM 1000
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
RC7_TRIM 1500
RC8_MAX 2000
RC8_MIN 1000
RC8_TRIM 1500
FLTMODE1 10
FLTMODE2 11
FLTMODE3 12
FLTMODE4 5
FLTMODE5 2
FLTMODE6 0
FLTMODE_CH 8
WP_LOITER_RAD 80
WP_RADIUS 50
RLL2SRV_RMAX 90
RLL2SRV_TCONST 0.250000
RLL_RATE_D 0.017430
RLL_RATE_FF 0.237212
RLL_RATE_I 0.25
RLL_RATE_P 0.3
PTCH2SRV_RMAX_DN 90
PTCH2SRV_RMAX_UP 90
PTCH2SRV_TCONST 0.25
PTCH_RATE_D 0.007265
PTCH_RATE_FF 0.595723
PTCH_RATE_I 0.11
PTCH_RATE_P 0.15
PTCH2SRV_RLL 1
NAVL1_PERIOD 15
ACRO_LOCKING 1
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
INS_GYR_CAL 0
";

/// Names SITL scripts commonly set, besides those of [`SITL_DEFAULTS`].
pub const SCRIPT_NAMES: &[&str] = &[
    "ARMING_CHECK",
    "SYSID_THISMAV",
    "SYSID_MYGCS",
    "BATT_MONITOR",
    "BATT_CAPACITY",
    "BATT_FS_LOW_ACT",
    "BATT_FS_CRT_ACT",
    "BATT_LOW_VOLT",
    "FS_SHORT_ACTN",
    "FS_LONG_ACTN",
    "FS_GCS_ENABL",
    "THR_FAILSAFE",
    "RTL_ALTITUDE",
    "RTL_RADIUS",
    "RTL_AUTOLAND",
    "TKOFF_ALT",
    "TKOFF_DIST",
    "WP_LOITER_RAD",
    "WP_RADIUS",
    "AIRSPEED_CRUISE",
    "FENCE_ENABLE",
    "FENCE_TYPE",
    "FENCE_ACTION",
    "SIM_WIND_SPD",
    "SIM_WIND_DIR",
    "SR0_POSITION",
    "LOG_BITMASK",
];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::emulator::params::{check_table, kind, Params};

    #[test]
    fn every_name_sitl_and_its_scripts_set_is_a_parameter() {
        let sr0 = crate::emulator::streams::SR0_PARAMS.map(|(name, _)| name);
        check_table::<Plane>(SITL_DEFAULTS, SCRIPT_NAMES);
        check_table::<Plane>(SITL_DEFAULTS, &sr0);
    }

    #[test]
    fn defaults_and_types_are_arduplanes() {
        let fresh = Params::<Plane>::new();
        let at = |k: Key<Plane>| fresh.at(k.index()).unwrap();
        assert_eq!(
            (at(ARMING_CHECK).value, at(ARMING_CHECK).kind),
            (1.0, kind::INT32)
        );
        assert_eq!(
            (at(AIRSPEED_MIN).value, at(AIRSPEED_MIN).kind),
            (9.0, kind::INT16)
        );
        assert_eq!(
            (at(WP_LOITER_RAD).value, at(WP_LOITER_RAD).kind),
            (60.0, kind::INT16)
        );
        assert_eq!(
            (at(TKOFF_ALT).value, at(TKOFF_ALT).kind),
            (50.0, kind::FLOAT)
        );
        let mut p = fresh.clone();
        p.load_defaults(SITL_DEFAULTS);
        assert_eq!(p.get(AIRSPEED_CRUISE), 22.0);
        assert_eq!((p.get(AIRSPEED_MIN), p.get(AIRSPEED_MAX)), (10.0, 30.0));
        assert_eq!(p.get(ROLL_LIMIT_DEG), 65.0);
        assert_eq!(p.get(WP_LOITER_RAD), 80.0);
        assert_eq!(p.get(BATT_MONITOR), 4.0);
    }
}
