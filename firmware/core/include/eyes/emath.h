/* The little floating-point maths the core needs, without libm: sine and cosine in double
 * precision (the fdlibm/FreeBSD kernels, < 1 ulp), rounding half away from zero (C's lround,
 * which the protocol's conversions use), degrees to radians. */
#ifndef EYES_EMATH_H
#define EYES_EMATH_H

#include <stdint.h>

double eyes_sin(double x);
double eyes_cos(double x);
/* x rounded to the nearest integer, halves away from zero (|x| < 2^62). */
int64_t eyes_round_half_away(double x);
/* Python's math.radians and math.degrees: x * (pi / 180) and x * (180 / pi). */
double eyes_radians(double degrees);
double eyes_degrees(double radians);
/* The attitude quaternion (w, x, y, z) of Z-Y-X Euler angles in degrees, as sim/imu.py's
 * euler_to_quaternion(radians(yaw), radians(pitch), radians(roll)), rounded to binary32. */
void eyes_euler_to_quaternion(double yaw_deg, double pitch_deg, double roll_deg, float q[4]);

#endif
