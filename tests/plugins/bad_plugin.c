/* Device plug-ins that are wrong in one way each, for the loader's refusals (test_device_plugin):
 * built once per BAD_* definition (tests/CMakeLists.txt). Without one it is a well-formed real
 * device that is not there: create refuses, naming why. BAD_FIRST_TABLE is not wrong: a device
 * built against ABI 1's first header, whose table ends before the fields appended since. */
#include <stdio.h>
#include <string.h>

#include "ariadne/haptic/device_plugin.h"

static ariadne_device* create(const char* options, char* error, size_t size) {
  (void)options;
#if defined(BAD_CAPS) || defined(BAD_PACED) || defined(BAD_FIRST_TABLE) || defined(BAD_NO_ORIENTATION) || \
    defined(BAD_NO_SET_TORQUE) || defined(BAD_TORQUE_LIMIT)
  static int dummy;
  (void)error;
  (void)size;
  return (ariadne_device*)&dummy;
#else
  snprintf(error, size, "no device on USB (is it plugged in and powered?)");
  return NULL;
#endif
}
static void destroy(ariadne_device* d) { (void)d; }
static int32_t status(ariadne_device* d) {
  (void)d;
  return ARIADNE_DEVICE_OK;
}
static int32_t capabilities(const ariadne_device* d, ariadne_device_caps* c) {
  (void)d;
  memset(c, 0, sizeof *c);
  for (int a = 0; a < 3; ++a) {
    c->workspace_lo[a] = -0.05;
    c->workspace_hi[a] = 0.05;
  }
#ifdef BAD_CAPS
  c->workspace_hi[1] = -0.1; /* below its low corner */
#endif
#ifdef BAD_PACED
  c->paces_loop = 1; /* and no wait_tick */
#endif
#if defined(BAD_NO_ORIENTATION) || defined(BAD_FIRST_TABLE)
  c->orientation = 1; /* NO_ORIENTATION: and no orientation function; FIRST_TABLE: beyond its table */
#endif
  c->max_force = 3;
  c->max_stiffness = 800;
  c->max_damping = 5;
  c->max_force_rate = 300;
  c->rate_hz = 1000;
  c->dof_in = c->dof_out = 3;
  return ARIADNE_DEVICE_OK;
}
static int32_t vec(const ariadne_device* d, double v[3]) {
  (void)d;
  v[0] = v[1] = v[2] = 0;
  return ARIADNE_DEVICE_OK;
}
static int32_t buttons(const ariadne_device* d, uint32_t* mask) {
  (void)d;
  *mask = 0;
  return ARIADNE_DEVICE_OK;
}
static int32_t set_force(ariadne_device* d, const double f[3]) {
  (void)d;
  (void)f;
  return ARIADNE_DEVICE_OK;
}

#if defined(BAD_NO_SET_TORQUE) || defined(BAD_TORQUE_LIMIT)
static int32_t max_torque(const ariadne_device* d, double* nm) { /* a torque, and no set_torque; or not a limit */
  (void)d;
#ifdef BAD_TORQUE_LIMIT
  *nm = -0.2;
#else
  *nm = 0.2;
#endif
  return ARIADNE_DEVICE_OK;
}
static void motor_torque(const ariadne_device* d, double t[3]) {
  (void)d;
  t[0] = t[1] = t[2] = 0;
}
#endif

#ifdef BAD_FIRST_TABLE
static int32_t trap(const ariadne_device* d, double q[4]) { /* beyond the table: a host must not call it */
  (void)d;
  q[0] = q[1] = q[2] = q[3] = 0.5;
  return ARIADNE_DEVICE_FAULT;
}
#endif
static ariadne_device_api api = {ARIADNE_DEVICE_ABI_VERSION, sizeof(ariadne_device_api), "bad", create, destroy,
                                 status, status, capabilities, vec, vec, buttons, set_force, NULL, NULL, NULL, NULL};

#ifndef BAD_NO_ENTRY
__attribute__((visibility("default"))) const ariadne_device_api* ariadne_device_plugin(uint32_t host) {
  (void)host;
#ifdef BAD_ABI
  api.abi_version = 99;
#endif
#ifdef BAD_SIZE
  api.size = 16;
#endif
#ifdef BAD_FIRST_TABLE
  api.size = ARIADNE_DEVICE_API_MIN_SIZE;
  api.orientation = trap;
#endif
#ifdef BAD_NO_SET_FORCE
  api.set_force = NULL;
#endif
#if defined(BAD_NO_SET_TORQUE) || defined(BAD_TORQUE_LIMIT)
  api.max_torque = max_torque;
  api.sim_motor_torque = motor_torque; /* the table's last field: it reaches the turning axis */
#endif
#ifdef BAD_REFUSES_HOST
  return NULL;
#endif
  return &api;
}
#endif
