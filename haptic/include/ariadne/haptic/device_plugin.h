/* The device plug-in ABI: a shared library that drives a haptic device for Ariadne's client and
 * ariadne-devicecheck, loaded at run time with dlopen (--device NAME, --device-plugin PATH).
 * Plain C, so that a backend can be built against a vendor SDK (OpenHaptics, Force Dimension DHD,
 * libnifalcon) with any compiler, outside this tree; docs/devices.md has the rules and examples.
 *
 * The library exports one symbol, ARIADNE_DEVICE_ENTRY:
 *     const ariadne_device_api* ariadne_device_plugin(uint32_t host_abi_version);
 * It returns its function table, or NULL when it cannot serve that host. The host refuses a
 * table whose abi_version is not its ARIADNE_DEVICE_ABI_VERSION, whose size is smaller than the
 * version's first table (ARIADNE_DEVICE_API_MIN_SIZE: fields appended later are read only from
 * tables that hold them), or that lacks a required function.
 *
 * Threads: create, open, capabilities, close and destroy run on the client's setup thread; the
 * per-tick calls (wait_tick, position, velocity, buttons, set_force, orientation,
 * angular_velocity, set_torque and the simulation hooks)
 * run on its 1 kHz loop thread only, once per tick each at most. The per-tick calls must not
 * allocate, take a lock another thread can hold for long, block (wait_tick excepted) or let an
 * exception or a longjmp cross the boundary. Units: metres, metres per second, newtons, in the
 * device's frame. Every call but destroy returns an ARIADNE_DEVICE_* status. */
#ifndef ARIADNE_HAPTIC_DEVICE_PLUGIN_H
#define ARIADNE_HAPTIC_DEVICE_PLUGIN_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* NOLINTBEGIN(readability-identifier-naming): C names, the ABI's own */

#define ARIADNE_DEVICE_ABI_VERSION 1u
#define ARIADNE_DEVICE_ENTRY "ariadne_device_plugin"

/* Statuses: the values of haptic::DeviceStatus. */
#define ARIADNE_DEVICE_OK 0
#define ARIADNE_DEVICE_NOT_OPEN 1    /* the call needs open first */
#define ARIADNE_DEVICE_UNAVAILABLE 2 /* the hardware or its driver is not there (unplugged) */
#define ARIADNE_DEVICE_BAD_VALUE 3   /* a non-finite or out-of-range argument was refused */
#define ARIADNE_DEVICE_FAULT 4       /* the device reports an error (amplifier, encoder, ...) */
#define ARIADNE_DEVICE_STALLED 5     /* wait_tick: the device's servo clock did not tick in time */

typedef struct ariadne_device ariadne_device; /* the plug-in's own state, opaque to the host */

typedef struct ariadne_device_caps {
  double workspace_lo[3], workspace_hi[3]; /* m: the box the stylus tip reaches */
  double max_force;                        /* N the motors may hold continuously */
  double max_stiffness;                    /* N/m a rendered spring may have */
  double max_damping;                      /* N·s/m */
  double max_force_rate;                   /* N/s the force may change by */
  double rate_hz;                          /* the servo rate the device is made for */
  uint32_t dof_in, dof_out;                /* sensed: 3 or 6; actuated: 3, 4 (a turning axis) or 6 */
  uint32_t buttons;                        /* how many */
  uint32_t orientation;                    /* 1: the device senses the stylus's orientation */
  uint32_t paces_loop;                     /* 1: wait_tick clocks the client's loop */
} ariadne_device_caps;

/* A simulated device's physics, for Ariadne's simulated person (NULL for a real device): the
 * person's hand force on the stylus, the hand's mass riding on it, a start state, one step of dt
 * seconds, and the force the motors hold now. Per-tick rules as above; none fails. */
typedef struct ariadne_device_sim_api {
  void (*set_hand_force)(ariadne_device* d, const double f[3]);
  void (*add_mass)(ariadne_device* d, double kg);
  void (*place)(ariadne_device* d, const double p[3], const double v[3]);
  void (*step)(ariadne_device* d, double dt);
  void (*motor_force)(const ariadne_device* d, double f[3]);
} ariadne_device_sim_api;

typedef struct ariadne_device_api {
  uint32_t abi_version; /* ARIADNE_DEVICE_ABI_VERSION, as the plug-in was built */
  uint32_t size;        /* sizeof(ariadne_device_api), as the plug-in was built */
  const char* name;     /* short, printable: "sim", "touch", "falcon" */

  /* options: the user's --device-options text ("" when none). On failure NULL, with the reason
   * (what is wrong, in words a user can act on) written to error[0 .. error_size). */
  ariadne_device* (*create)(const char* options, char* error, size_t error_size);
  void (*destroy)(ariadne_device* d);
  int32_t (*open)(ariadne_device* d);
  int32_t (*close)(ariadne_device* d);
  int32_t (*capabilities)(const ariadne_device* d, ariadne_device_caps* caps);
  int32_t (*position)(const ariadne_device* d, double p[3]);
  int32_t (*velocity)(const ariadne_device* d, double v[3]);
  int32_t (*buttons)(const ariadne_device* d, uint32_t* mask);
  int32_t (*set_force)(ariadne_device* d, const double f[3]); /* the device clamps at its limit */

  /* Needed when the capabilities say paces_loop (else the client's own timer clocks the loop and
   * this is never called; it may be NULL). A device that paces its servo loop (OpenHaptics'
   * scheduler, DHD) blocks here until its next tick, at most timeout_ns, and returns
   * ARIADNE_DEVICE_STALLED when the tick did not come. */
  int32_t (*wait_tick)(ariadne_device* d, int64_t timeout_ns);
  /* Optional: NULL for a real device. */
  const ariadne_device_sim_api* sim;
  /* Appended within ABI 1: the host reads these only from a table whose `size` covers them (a
   * plug-in built against an older header ends its table before them). NULL: none. */
  /* Needed when the capabilities say orientation: the stylus's orientation in the device frame
   * as a unit quaternion x, y, z, w (a per-tick call). */
  int32_t (*orientation)(const ariadne_device* d, double q[4]);
  /* A simulated device with a rotational axis: the person's hand turns the stylus to q (x, y, z,
   * w; per-tick rules; a non-unit q is ignored). */
  void (*sim_turn)(ariadne_device* d, const double q[4]);
  /* A turning axis about the stylus's z (a motor on its roll, as 6-DOF devices have), appended
   * next. max_torque (setup, after capabilities): the N·m the motors turn it with, 0 for none
   * (then set_torque is never called; NULL: 0). angular_velocity: the stylus's, rad/s, device
   * frame (per tick; needed for a turning axis). set_torque: N·m, the device clamps at its limit
   * and renders what its axes can (per tick; needed when max_torque > 0). */
  int32_t (*max_torque)(const ariadne_device* d, double* nm);
  int32_t (*angular_velocity)(const ariadne_device* d, double w[3]);
  int32_t (*set_torque)(ariadne_device* d, const double tau[3]);
  /* Its simulation hooks: the person's torque on the stylus, the inertia their hand adds to the
   * axis, the torque the motors hold now (per-tick rules; NULL: no simulated turning axis). */
  void (*sim_hand_torque)(ariadne_device* d, const double tau[3]);
  void (*sim_add_inertia)(ariadne_device* d, double kg_m2);
  void (*sim_motor_torque)(const ariadne_device* d, double tau[3]);
} ariadne_device_api;
/* The smallest table the host takes: ABI 1's as first published, up to sim. */
#define ARIADNE_DEVICE_API_MIN_SIZE (offsetof(ariadne_device_api, sim) + sizeof(const ariadne_device_sim_api*))
/* Whether a table of `size` bytes holds `field` (appended fields). */
#define ARIADNE_DEVICE_API_HAS(api, field) ((api)->size >= offsetof(ariadne_device_api, field) + sizeof((api)->field))

typedef const ariadne_device_api* (*ariadne_device_entry_fn)(uint32_t host_abi_version);

/* NOLINTEND(readability-identifier-naming) */

#ifdef __cplusplus
}
#endif

#endif /* ARIADNE_HAPTIC_DEVICE_PLUGIN_H */
