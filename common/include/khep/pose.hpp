// The planar pose and angle vocabulary of every C++ part of khep (host
// modules, the simulator, the tools): one pose in doubles, its fixed-point
// twin, the conversions between them, one angle wrap, one IR count.
//
// Frames and units (REP 103): x right, y up, theta counter-clockwise from +x.
// Pose2 is metres and radians. PoseFx is what the fixed-point paths and the
// wire carry: micrometres and a binary angle (angle32: 2^32 == one turn, see
// fixed.h), so it wraps for free and is bit-identical on x86-64 and m68k.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "khep/fixed.h"
#include "khep/proto.h"

namespace khep
{

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kTwoPi = 2.0 * kPi;
inline constexpr double kDegToRad = kPi / 180.0;
inline constexpr double kRadToDeg = 180.0 / kPi;

// The Khepera II's proximity / ambient sensors, numbered as on the hardware
// sheet (the wire's KHEP_IR_COUNT).
inline constexpr int kIrCount = static_cast<int>(KHEP_IR_COUNT);

struct Pose2 {
	double x_m = 0;
	double y_m = 0;
	double theta_rad = 0;
};

struct PoseFx {
	int32_t x_um = 0;
	int32_t y_um = 0;
	angle32_t theta = 0;
};

// An angle wrapped into (-pi, pi]. std::remainder is exact, so a wrapped
// angle differs from the input by a whole number of (double) turns.
inline double WrapAngle(double a_rad)
{
	double a = std::remainder(a_rad, kTwoPi);
	if (a <= -kPi)
		a += kTwoPi;
	return a;
}

// angle32 -> radians in [-pi, pi) (the bit pattern read as signed).
inline double RadFromAngle32(angle32_t a)
{
	return static_cast<double>(static_cast<int32_t>(a)) * (kPi / 2147483648.0);
}

// Radians, any value, -> angle32 modulo one turn, rounded to nearest.
inline angle32_t Angle32FromRad(double rad)
{
	double turns = rad / kTwoPi;
	turns -= std::floor(turns);
	return static_cast<angle32_t>(static_cast<uint64_t>(std::llround(turns * 4294967296.0)) &
	                              0xffffffffull);
}

// Radians -> angle16 (the wire's heading unit): the top half of angle32.
inline angle16_t Angle16FromRad(double rad)
{
	return static_cast<angle16_t>(Angle32FromRad(rad) >> 16);
}

// Metres -> micrometres, rounded to nearest and clamped to +-2000 m (so a
// diverged estimate cannot overflow int32).
inline int32_t UmFromM(double m)
{
	return static_cast<int32_t>(std::clamp(std::round(m * 1e6), -2.0e9, 2.0e9));
}

inline Pose2 PoseFromFx(const PoseFx &p)
{
	return {p.x_um * 1e-6, p.y_um * 1e-6, RadFromAngle32(p.theta)};
}

inline PoseFx FxFromPose(const Pose2 &p)
{
	return {UmFromM(p.x_m), UmFromM(p.y_m), Angle32FromRad(p.theta_rad)};
}

} // namespace khep
