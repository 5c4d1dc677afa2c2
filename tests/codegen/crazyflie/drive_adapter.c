/* Calls the generated Crazyflie adapter once, as the firmware would, with a
 * fixed state and setpoint (the values tests/codegen/test_export.cpp maps
 * itself), and prints the command it leaves in control_t. */
#include <stdio.h>

#include "stabilizer_types.h"

void controllerOutOfTreeInit(void);
bool controllerOutOfTreeTest(void);
void controllerOutOfTree(control_t* control, const setpoint_t* setpoint, const sensorData_t* sensors,
                         const state_t* state, const stabilizerStep_t stabilizerStep);

int main(void) {
  state_t state = {0};
  sensorData_t sensors = {0};
  setpoint_t setpoint = {0};
  control_t control = {0};
  state.attitude.roll = 10.0f;
  state.attitude.pitch = -5.0f; /* legacy CF2: pitch inverted, i.e. theta = +5 deg */
  state.attitude.yaw = 20.0f;
  sensors.gyro.x = 5.0f;
  sensors.gyro.y = -3.0f;
  sensors.gyro.z = 2.0f;
  state.position.x = 0.1f;
  state.position.y = -0.2f;
  state.position.z = 0.5f;
  state.velocity.x = 0.01f;
  state.velocity.y = 0.02f;
  state.velocity.z = -0.03f;
  setpoint.position.z = 1.0f;
  setpoint.attitude.yaw = 0.0f;
  controllerOutOfTreeInit();
  if (!controllerOutOfTreeTest()) return 1;
  controllerOutOfTree(&control, &setpoint, &sensors, &state, 0);
  printf("mode %d forces %.9g %.9g %.9g %.9g\n", (int)control.controlMode, control.normalizedForces[0],
         control.normalizedForces[1], control.normalizedForces[2], control.normalizedForces[3]);
  return 0;
}
