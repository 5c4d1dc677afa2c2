/* A stand-in for the Crazyflie firmware's src/modules/interface/stabilizer_types.h
 * (and imu_types.h), written for qcd's tests: only the types and fields the
 * generated adapter reads or writes, with the firmware's names, types and
 * units (checked against bitcraze/crazyflie-firmware at 2a18fc29). Not the
 * firmware's file. */
#ifndef QCD_TEST_STABILIZER_TYPES_H
#define QCD_TEST_STABILIZER_TYPES_H

#include <stdbool.h>
#include <stdint.h>

typedef union {
  struct {
    float x, y, z;
  };
  float axis[3];
} Axis3f;

typedef struct {
  uint32_t timestamp;
  float roll, pitch, yaw; /* deg; the state's pitch is inverted (legacy CF2) */
} attitude_t;

struct vec3_s {
  uint32_t timestamp;
  float x, y, z;
};
typedef struct vec3_s point_t;
typedef struct vec3_s velocity_t;
typedef struct vec3_s acc_t;

typedef struct {
  Axis3f acc;  /* Gs */
  Axis3f gyro; /* deg/s */
  Axis3f mag;
} sensorData_t;

typedef struct {
  attitude_t attitude; /* deg */
  point_t position;    /* m */
  velocity_t velocity; /* m/s */
  acc_t acc;
} state_t;

typedef enum { controlModeLegacy = 0, controlModeForceTorque = 1, controlModeForce = 2 } control_mode_t;

typedef struct {
  union {
    struct {
      int16_t roll, pitch, yaw;
      float thrust;
    };
    struct {
      float thrustSi;
      float torque[3];
    };
    float normalizedForces[4]; /* 0 ... 1 */
  };
  control_mode_t controlMode;
} control_t;

typedef struct {
  uint32_t timestamp;
  attitude_t attitude;     /* deg */
  attitude_t attitudeRate; /* deg/s */
  float thrust;
  point_t position;        /* m */
  velocity_t velocity;     /* m/s */
  acc_t acceleration;      /* m/s^2 */
} setpoint_t;

typedef uint32_t stabilizerStep_t;

#endif
