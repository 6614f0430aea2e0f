/*
 * khep wire protocol: the single source of truth for every byte between the
 * Khepera II firmware and the host. Both sides compile this text unchanged:
 * C99, no globals, no allocation, only <stdint.h>, <stddef.h>, <stdbool.h>.
 *
 * Frame (all multi-byte fields little-endian, packed with shifts):
 *
 *   0xAA | len | seq | id | payload[len] | crc_lo | crc_hi
 *
 *   len   payload length in bytes, 0..KHEP_MAX_PAYLOAD
 *   seq   per-sender frame counter, wraps at 256; gaps are counted by the parser
 *   id    enum khep_msg_id
 *   crc   CRC-16/MCRF4XX (MAVLink's X.25: init 0xFFFF, reflected poly 0x8408,
 *         no final xor; check value 0x6F91 for "123456789") over len, seq, id,
 *         payload and then the message's seed byte
 *
 * Why a start marker and not byte stuffing: frames are short (<= 70 bytes),
 * the telemetry stream is continuous, and a fixed header keeps the firmware
 * encoder a straight copy with no worst-case doubling of the TX ring. The
 * marker may also occur inside a frame; the parser resynchronises by
 * rescanning its buffer after every rejected frame (frame.c), so garbage
 * that happens to look like a header never costs a following valid frame.
 *
 * Why a seed per message (MAVLink's crc_extra): a peer built from a header
 * with a different field list for a message computes a different seed, so
 * its frames fail the CRC instead of being misread. HELLO and REQUEST are
 * frozen forever (layout and seed), so any two builds can still identify
 * each other and the host can report both versions on a mismatch.
 *
 * Link budget (DESIGN.md 4): 115200 baud 8N2 = 11 bits a byte = 10472 B/s.
 * TELEMETRY at 50 Hz (46 B a frame) plus AMBIENT every 5th frame (26 B)
 * is 2560 B/s, 24.4 % of the link, under the quarter the design allows;
 * KHEP_LINK_BUDGET_OK() below checks it at compile time.
 *
 * Bump KHEP_PROTO_VERSION on every wire change. The seeds and
 * KHEP_SCHEMA_HASH are recomputed from the field lists by tools/proto_lint
 * and a ctest fails when they drift from the values written here.
 */
#ifndef KHEP_PROTO_H
#define KHEP_PROTO_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define KHEP_PROTO_VERSION 1u
#define KHEP_SCHEMA_HASH 0x9249c112u /* proto_lint computes it */

#define KHEP_SOF 0xAAu
#define KHEP_MAX_PAYLOAD 64u
#define KHEP_FRAME_OVERHEAD 6u /* sof, len, seq, id, crc16 */
#define KHEP_MAX_FRAME (KHEP_MAX_PAYLOAD + KHEP_FRAME_OVERHEAD)
#define KHEP_TEXT_MAX 48u /* TEXT payload: bytes of text, no terminator */
#define KHEP_IR_COUNT 8u

/* Error codes returned by imperative functions (0 is success). */
#define KHEP_EINVAL (-1)   /* argument out of contract */
#define KHEP_ESHORT (-2)   /* buffer too small or payload too short */
#define KHEP_ECRC (-3)     /* checksum mismatch */
#define KHEP_ERANGE (-4)   /* value outside its documented range */
#define KHEP_ETIMEOUT (-5) /* no answer in time */
#define KHEP_EBUSY (-6)    /* resource busy, try again */

#if defined(__GNUC__)
#define KHEP_MUST_CHECK __attribute__((warn_unused_result))
#else
#define KHEP_MUST_CHECK
#endif

/* Message direction, for dispatch and for rejecting misdirected frames. */
#define KHEP_DIR_R2H 1 /* robot to host */
#define KHEP_DIR_H2R 2 /* host to robot */

/*
 * The message table.
 *  id     wire id (robot-to-host 0x01..0x1F, host-to-robot 0x20..0x3F)
 *  NAME   enum suffix, name: struct and function stem
 *  dir    KHEP_DIR_R2H or KHEP_DIR_H2R
 *  len    payload bytes (TEXT: the maximum); checked against the fields
 *  seed   CRC seed: proto_lint recomputes it; a ctest fails on drift
 */
/* The message and field tables are laid out by hand. */
/* clang-format off */
/*  id    NAME            name            dir           len  seed */
#define KHEP_FIXED_MSGS(X)                                                  \
	X(0x01, HELLO,          hello,          KHEP_DIR_R2H, 10, 0x5a)     \
	X(0x02, INFO,           info,           KHEP_DIR_R2H, 20, 0xc2)     \
	X(0x03, PONG,           pong,           KHEP_DIR_R2H,  8, 0xc7)     \
	X(0x04, ACK,            ack,            KHEP_DIR_R2H,  2, 0x13)     \
	X(0x05, NACK,           nack,           KHEP_DIR_R2H,  3, 0x47)     \
	X(0x06, FAULT,          fault,          KHEP_DIR_R2H,  8, 0x84)     \
	X(0x08, KTEST,          ktest,          KHEP_DIR_R2H,  8, 0xd7)     \
	X(0x09, STATS,          stats,          KHEP_DIR_R2H, 22, 0xf8)     \
	X(0x10, TELEMETRY,      telemetry,      KHEP_DIR_R2H, 40, 0x47)     \
	X(0x11, AMBIENT,        ambient,        KHEP_DIR_R2H, 20, 0x9f)     \
	X(0x20, REQUEST,        request,        KHEP_DIR_H2R,  1, 0xb0)     \
	X(0x21, SET_SPEED,      set_speed,      KHEP_DIR_H2R,  4, 0x4d)     \
	X(0x22, STOP,           stop,           KHEP_DIR_H2R,  1, 0x43)     \
	X(0x23, RESET_ODOMETRY, reset_odometry, KHEP_DIR_H2R, 10, 0xfb)     \
	X(0x24, SET_STREAM,     set_stream,     KHEP_DIR_H2R,  4, 0x7d)     \
	X(0x25, PING,           ping,           KHEP_DIR_H2R,  4, 0x13)     \
	X(0x26, LED,            led,            KHEP_DIR_H2R,  2, 0x25)     \
	X(0x27, SET_CONFIG,     set_config,     KHEP_DIR_H2R, 14, 0x79)     \
	X(0x28, SELF_TEST,      self_test,      KHEP_DIR_H2R,  1, 0xec)

/* TEXT has a variable length (0..KHEP_TEXT_MAX), so its codec is hand written. */
#define KHEP_MSGS(X)                                                        \
	KHEP_FIXED_MSGS(X)                                                  \
	X(0x07, TEXT,           text,           KHEP_DIR_R2H, 48, 0xe7)

/*
 * Field lists. F(type, name) is a scalar, A(type, name, count) an array.
 * Types: u8 u16 u32 i16 i32, little-endian on the wire, in list order.
 * Every physical quantity carries its unit in its name.
 */

/* HELLO (frozen): robot to host at boot and in answer to REQUEST(HELLO). */
#define KHEP_HELLO_FIELDS(F, A)                                              \
	F(u16, proto_version)   /* KHEP_PROTO_VERSION of the sender */       \
	F(u16, fw_version)      /* firmware version, major << 8 | minor */   \
	F(u32, schema_hash)     /* KHEP_SCHEMA_HASH of the sender */         \
	F(u8, board)            /* enum khep_board */                        \
	F(u8, boot_reason)      /* enum khep_boot_reason */

/* INFO: the robot's constants and stream settings, after HELLO and on request. */
#define KHEP_INFO_FIELDS(F, A)                                               \
	F(u32, wheel_base_um)   /* wheel centre to centre, micrometres */    \
	F(u32, pulse_nm)        /* wheel travel per encoder pulse, nm */     \
	F(u16, watchdog_ms)     /* link watchdog timeout, 0 = disabled */    \
	F(u16, speed_max)       /* |wheel speed| limit, pulses per 10 ms */  \
	F(u16, accel_max)       /* speed change limit, pulses/10 ms a tick */ \
	F(u16, period_ms)       /* TELEMETRY period, 0 = stream off */       \
	F(u8, stream_flags)     /* enum khep_stream bits */                  \
	F(u8, ambient_every)    /* AMBIENT after every Nth TELEMETRY, 0 off */ \
	F(u8, tick_ms)          /* scheduler tick */                         \
	F(u8, ir_count)         /* proximity sensors, KHEP_IR_COUNT */

/* PONG: answer to PING, with the firmware time it was handled. */
#define KHEP_PONG_FIELDS(F, A)                                               \
	F(u32, token)           /* copied from PING */                       \
	F(u32, t_ms)            /* firmware time */

/* ACK: a host command was accepted and carried out. */
#define KHEP_ACK_FIELDS(F, A)                                                \
	F(u8, id)               /* id of the acknowledged frame */           \
	F(u8, seq)              /* seq of the acknowledged frame */

/* NACK: a host command was refused; nothing of it was carried out. */
#define KHEP_NACK_FIELDS(F, A)                                               \
	F(u8, id)               /* id of the refused frame */                \
	F(u8, seq)              /* seq of the refused frame */               \
	F(u8, reason)           /* enum khep_nack_reason */

/* FAULT: something went wrong on the robot (also flagged in TELEMETRY status). */
#define KHEP_FAULT_FIELDS(F, A)                                              \
	F(u32, t_ms)            /* firmware time of the fault */             \
	F(u8, code)             /* enum khep_fault_code */                        \
	F(u8, detail)           /* code specific, e.g. sensor index */       \
	F(u16, count)           /* how often this code fired since boot */

/* KTEST: one line of the kernel self-test (answer to SELF_TEST). */
#define KHEP_KTEST_FIELDS(F, A)                                              \
	F(u16, fn_code)         /* BIOS function code that was called */     \
	F(u8, trap)             /* trap vector used (0 or 6), 0xFF = none */ \
	F(u8, status)           /* enum khep_ktest_status */                 \
	F(i32, result)          /* the call's d0 */

/* STATS: link counters of the firmware (answer to REQUEST(STATS)). */
#define KHEP_STATS_FIELDS(F, A)                                              \
	F(u32, t_ms)            /* firmware time */                          \
	F(u32, rx_ok)           /* valid frames received */                  \
	F(u16, rx_bad_crc)      /* frames with a bad CRC */                  \
	F(u16, rx_bad_len)      /* frames with an impossible length */       \
	F(u16, rx_unknown_id)   /* headers with an unknown message id */     \
	F(u16, rx_seq_gaps)     /* host frames missed, by sequence number */ \
	F(u16, rx_skipped)      /* bytes skipped while hunting for 0xAA */   \
	F(u16, tx_drops)        /* frames dropped whole: TX ring full */     \
	F(u16, watchdog_trips)  /* link watchdog firings since boot */

/* TELEMETRY: the sampled state, every period_ms (default 20 ms). */
#define KHEP_TELEMETRY_FIELDS(F, A)                                          \
	F(u32, t_ms)            /* firmware time of sampling */              \
	F(i32, left_pulses)     /* left encoder, cumulative, wraps */        \
	F(i32, right_pulses)    /* right encoder, cumulative, wraps */       \
	A(u16, ir, 8)           /* proximity 0..1023, larger = nearer */     \
	F(i32, x_um)            /* firmware odometry pose, micrometres */    \
	F(i32, y_um)                                                         \
	F(u16, heading)         /* binary angle, 65536 = one turn, CCW */    \
	F(u16, status)          /* enum khep_status bits */

/* AMBIENT: ambient light, every ambient_every-th TELEMETRY or on request. */
#define KHEP_AMBIENT_FIELDS(F, A)                                            \
	F(u32, t_ms)            /* firmware time of sampling */              \
	A(u16, ambient, 8)      /* 0..1023, smaller = more light */

/* REQUEST (frozen): ask the robot to send a message now. */
#define KHEP_REQUEST_FIELDS(F, A)                                            \
	F(u8, what)             /* enum khep_request_what */

/* SET_SPEED: wheel speed set points, clamped to speed_max, ramped by accel_max. */
#define KHEP_SET_SPEED_FIELDS(F, A)                                          \
	F(i16, left)            /* pulses per 10 ms (about 8 mm/s a unit) */ \
	F(i16, right)

/* STOP: both wheels to zero at once (no ramp). */
#define KHEP_STOP_FIELDS(F, A)                                               \
	F(u8, reason)           /* enum khep_stop_reason, for the log */

/* RESET_ODOMETRY: set the firmware pose (the encoder counters are kept). */
#define KHEP_RESET_ODOMETRY_FIELDS(F, A)                                     \
	F(i32, x_um)            /* micrometres */                            \
	F(i32, y_um)                                                         \
	F(u16, heading)         /* binary angle, 65536 = one turn */

/* SET_STREAM: telemetry period and content. */
#define KHEP_SET_STREAM_FIELDS(F, A)                                         \
	F(u16, period_ms)       /* 0 = off, else 10..1000, a multiple of 10 */ \
	F(u8, flags)            /* enum khep_stream bits */                  \
	F(u8, ambient_every)    /* AMBIENT after every Nth TELEMETRY, 0 off */

/* PING: round-trip probe; the robot answers PONG (and no ACK). */
#define KHEP_PING_FIELDS(F, A)                                               \
	F(u32, token)           /* opaque, echoed in PONG */

/* LED: one of the two user LEDs. */
#define KHEP_LED_FIELDS(F, A)                                                \
	F(u8, led)              /* 0 or 1 */                                 \
	F(u8, action)           /* enum khep_led_action */

/* SET_CONFIG: robot constants at run time; a field of 0 keeps its value. */
#define KHEP_SET_CONFIG_FIELDS(F, A)                                         \
	F(u32, wheel_base_um)   /* 40000..70000 */                           \
	F(u32, pulse_nm)        /* 50000..120000 */                          \
	F(u16, watchdog_ms)     /* 50..10000, 0xFFFF = disable */            \
	F(u16, speed_max)       /* 1..127 pulses per 10 ms */                \
	F(u16, accel_max)       /* 1..255 pulses/10 ms per tick */

/* SELF_TEST: exercise every kernel call once; KTEST lines, then ACK. */
#define KHEP_SELF_TEST_FIELDS(F, A)                                          \
	F(u8, flags)            /* enum khep_self_test_flags bits */
/* clang-format on */

/* Enumerations carried in the fields above. */
enum khep_board {
	KHEP_BOARD_KHEPERA2 = 1, /* the robot, on the K-Team BIOS */
	KHEP_BOARD_SIM = 2,      /* firmware core inside khep-sim */
	KHEP_BOARD_FAKE = 3,     /* scripted HAL of the unit tests */
};

enum khep_boot_reason {
	KHEP_BOOT_POWER_ON = 0,
	KHEP_BOOT_REQUEST = 1, /* HELLO sent in answer to REQUEST(HELLO) */
};

enum khep_stream {
	KHEP_STREAM_TELEMETRY = 1u << 0,
	KHEP_STREAM_AMBIENT = 1u << 1,
};

enum khep_status {
	KHEP_STATUS_WATCHDOG = 1u << 0,  /* wheels held stopped by the watchdog */
	KHEP_STATUS_TX_DROP = 1u << 1,   /* frames dropped since the last TELEMETRY */
	KHEP_STATUS_MOVING = 1u << 2,    /* a wheel set point is not zero */
	KHEP_STATUS_RAMPING = 1u << 3,   /* a wheel has not reached its set point */
	KHEP_STATUS_CLAMPED = 1u << 4,   /* the last SET_SPEED was clamped */
	KHEP_STATUS_SENSOR = 1u << 5,    /* a sensor read failed this period */
	KHEP_STATUS_ODOM_JUMP = 1u << 6, /* an encoder step was implausible */
};

enum khep_nack_reason {
	KHEP_NACK_BAD_LEN = 1,     /* payload length wrong for the id */
	KHEP_NACK_RANGE = 2,       /* a field is outside its documented range */
	KHEP_NACK_UNSUPPORTED = 3, /* robot-to-host id, or not on this board */
	KHEP_NACK_BUSY = 4,        /* try again later */
};

enum khep_fault_code {
	KHEP_FAULT_WATCHDOG = 1,    /* no valid host frame for watchdog_ms */
	KHEP_FAULT_SENSOR = 2,      /* detail: sensor index */
	KHEP_FAULT_TX_OVERFLOW = 3, /* detail: frames dropped, saturated */
	KHEP_FAULT_RX_OVERFLOW = 4, /* serial input overran */
	KHEP_FAULT_ODOM_JUMP = 5,   /* detail: 0 left, 1 right */
	KHEP_FAULT_ASSERT = 6,      /* detail: assertion site */
};

enum khep_ktest_status {
	KHEP_KTEST_OK = 0,      /* called; result is what it returned */
	KHEP_KTEST_SKIPPED = 1, /* not called (e.g. motors without flag) */
	KHEP_KTEST_FAILED = 2,  /* returned an error value */
	KHEP_KTEST_DONE = 3,    /* last line; result = calls made */
};

enum khep_self_test_flags {
	KHEP_SELF_TEST_MOTORS = 1u << 0,  /* include calls that move the wheels */
	KHEP_SELF_TEST_GUESSED = 1u << 1, /* also call unconfirmed (guessed) codes */
	KHEP_SELF_TEST_IR_DUMP = 1u << 2, /* dump the raw IR sensor block */
	KHEP_SELF_TEST_ALL = 0x07u,       /* other bits: NACK RANGE */
};

enum khep_request_what {
	KHEP_REQUEST_HELLO = 0, /* HELLO then INFO */
	KHEP_REQUEST_INFO = 1,
	KHEP_REQUEST_AMBIENT = 2,
	KHEP_REQUEST_STATS = 3,
};

enum khep_stop_reason {
	KHEP_STOP_HOST = 0,
	KHEP_STOP_SHUTDOWN = 1,
	KHEP_STOP_EMERGENCY = 2,
};

enum khep_led_action {
	KHEP_LED_OFF = 0,
	KHEP_LED_ON = 1,
	KHEP_LED_TOGGLE = 2,
};

/* ---- generated from the table: ids, lengths, seeds, structs, codecs ---- */

#define KHEP_CTYPE_u8 uint8_t
#define KHEP_CTYPE_u16 uint16_t
#define KHEP_CTYPE_u32 uint32_t
#define KHEP_CTYPE_i16 int16_t
#define KHEP_CTYPE_i32 int32_t
#define KHEP_SIZE_u8 1
#define KHEP_SIZE_u16 2
#define KHEP_SIZE_u32 4
#define KHEP_SIZE_i16 2
#define KHEP_SIZE_i32 4

enum khep_msg_id {
#define KHEP_X_ID(id, NAME, name, dir, len, seed) KHEP_MSG_##NAME = id,
	KHEP_MSGS(KHEP_X_ID)
#undef KHEP_X_ID
};

/* Little-endian primitives: shifts only, any alignment, any host order. */
static inline uint8_t *khep_put_u8(uint8_t *p, uint8_t v)
{
	p[0] = v;
	return p + 1;
}
static inline uint8_t *khep_put_u16(uint8_t *p, uint16_t v)
{
	p[0] = (uint8_t)v;
	p[1] = (uint8_t)(v >> 8);
	return p + 2;
}
static inline uint8_t *khep_put_u32(uint8_t *p, uint32_t v)
{
	p[0] = (uint8_t)v;
	p[1] = (uint8_t)(v >> 8);
	p[2] = (uint8_t)(v >> 16);
	p[3] = (uint8_t)(v >> 24);
	return p + 4;
}
static inline uint8_t *khep_put_i16(uint8_t *p, int16_t v)
{
	return khep_put_u16(p, (uint16_t)v);
}
static inline uint8_t *khep_put_i32(uint8_t *p, int32_t v)
{
	return khep_put_u32(p, (uint32_t)v);
}
static inline const uint8_t *khep_get_u8(const uint8_t *p, uint8_t *v)
{
	*v = p[0];
	return p + 1;
}
static inline const uint8_t *khep_get_u16(const uint8_t *p, uint16_t *v)
{
	*v = (uint16_t)(p[0] | (uint16_t)p[1] << 8);
	return p + 2;
}
static inline const uint8_t *khep_get_u32(const uint8_t *p, uint32_t *v)
{
	*v = (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
	return p + 4;
}
/* Two's complement conversion without implementation-defined casts. */
static inline const uint8_t *khep_get_i16(const uint8_t *p, int16_t *v)
{
	uint16_t u;
	p = khep_get_u16(p, &u);
	*v = u < 0x8000u ? (int16_t)u : (int16_t)(-(int32_t)(0x10000u - u));
	return p;
}
static inline const uint8_t *khep_get_i32(const uint8_t *p, int32_t *v)
{
	uint32_t u;
	p = khep_get_u32(p, &u);
	*v = u < 0x80000000u ? (int32_t)u : -(int32_t)(0xFFFFFFFFu - u) - 1;
	return p;
}

/* Field expansions used below and by tools (proto_lint, mkfixture, the C++ wrapper). */
#define KHEP_FIELD_DECL(t, n) KHEP_CTYPE_##t n;
#define KHEP_ARRAY_DECL(t, n, c) KHEP_CTYPE_##t n[c];
#define KHEP_FIELD_SIZE(t, n) +KHEP_SIZE_##t
#define KHEP_ARRAY_SIZE(t, n, c) +KHEP_SIZE_##t *(c)
#define KHEP_FIELD_PACK(t, n) p = khep_put_##t(p, m->n);
#define KHEP_ARRAY_PACK(t, n, c)              \
	for (i = 0; i < (c); i++) {           \
		p = khep_put_##t(p, m->n[i]); \
	}
#define KHEP_FIELD_UNPACK(t, n) q = khep_get_##t(q, &m->n);
#define KHEP_ARRAY_UNPACK(t, n, c)             \
	for (i = 0; i < (c); i++) {            \
		q = khep_get_##t(q, &m->n[i]); \
	}

/* struct khep_<name>: the decoded payload, one member per field. */
#define KHEP_X_STRUCT(id, NAME, name, dir, len, seed)                  \
	struct khep_##name {                                           \
		KHEP_##NAME##_FIELDS(KHEP_FIELD_DECL, KHEP_ARRAY_DECL) \
	};
KHEP_FIXED_MSGS(KHEP_X_STRUCT)
#undef KHEP_X_STRUCT

/* TEXT: len bytes of text (not NUL-terminated on the wire). */
struct khep_text {
	uint8_t len;                  /* 0..KHEP_TEXT_MAX */
	char text[KHEP_TEXT_MAX + 1]; /* NUL-terminated after unpack */
};

/*
 * KHEP_<NAME>_LEN: payload size from the table, KHEP_<NAME>_SEED its seed.
 * The table's len column must equal the sum of the field sizes (checked below).
 */
#define KHEP_X_LEN(id, NAME, name, dir, len, seed) \
	KHEP_##NAME##_LEN = len, KHEP_##NAME##_SEED = seed,
enum { KHEP_MSGS(KHEP_X_LEN) KHEP_LEN_END_ };
#undef KHEP_X_LEN

#define KHEP_STATIC_ASSERT(cond, tag) typedef char khep_assert_##tag[(cond) ? 1 : -1]
#define KHEP_X_CHECK(id, NAME, name, dir, len, seed)                                              \
	KHEP_STATIC_ASSERT((0 KHEP_##NAME##_FIELDS(KHEP_FIELD_SIZE, KHEP_ARRAY_SIZE)) == (len) && \
	                           (len) <= KHEP_MAX_PAYLOAD,                                     \
	                   name);
KHEP_FIXED_MSGS(KHEP_X_CHECK)
#undef KHEP_X_CHECK
KHEP_STATIC_ASSERT(KHEP_TEXT_LEN == KHEP_TEXT_MAX, text_len);

/* TELEMETRY at 50 Hz plus AMBIENT at 10 Hz must fit a quarter of 115200 8N2. */
#define KHEP_LINK_BUDGET_OK()                                \
	(((KHEP_TELEMETRY_LEN + KHEP_FRAME_OVERHEAD) * 50u + \
	  (KHEP_AMBIENT_LEN + KHEP_FRAME_OVERHEAD) * 10u) *  \
	         4u <                                        \
	 115200u / 11u)
KHEP_STATIC_ASSERT(KHEP_LINK_BUDGET_OK(), link_budget);

/*
 * khep_<name>_pack(): write the payload of *m to buf, which must hold
 * KHEP_<NAME>_LEN bytes. Returns the bytes written. Never fails.
 * khep_<name>_unpack(): read a payload of len bytes into *m.
 * Returns 0, or KHEP_ESHORT when len != KHEP_<NAME>_LEN (m untouched).
 */
#define KHEP_X_CODEC(id, NAME, name, dir, len_, seed)                                      \
	static inline size_t khep_##name##_pack(const struct khep_##name *m, uint8_t *buf) \
	{                                                                                  \
		uint8_t *p = buf;                                                          \
		size_t i = 0;                                                              \
		KHEP_##NAME##_FIELDS(KHEP_FIELD_PACK, KHEP_ARRAY_PACK)(void) i;            \
		return (size_t)(p - buf);                                                  \
	}                                                                                  \
	static inline int khep_##name##_unpack(struct khep_##name *m, const uint8_t *buf,  \
	                                       size_t len)                                 \
	{                                                                                  \
		const uint8_t *q = buf;                                                    \
		size_t i = 0;                                                              \
		if (len != (size_t)(len_)) {                                               \
			return KHEP_ESHORT;                                                \
		}                                                                          \
		KHEP_##NAME##_FIELDS(KHEP_FIELD_UNPACK, KHEP_ARRAY_UNPACK)(void) i;        \
		(void)q;                                                                   \
		return 0;                                                                  \
	}
KHEP_FIXED_MSGS(KHEP_X_CODEC)
#undef KHEP_X_CODEC

static inline size_t khep_text_pack(const struct khep_text *m, uint8_t *buf)
{
	size_t n = m->len <= KHEP_TEXT_MAX ? m->len : KHEP_TEXT_MAX;
	size_t i;
	for (i = 0; i < n; i++) {
		buf[i] = (uint8_t)m->text[i];
	}
	return n;
}
static inline int khep_text_unpack(struct khep_text *m, const uint8_t *buf, size_t len)
{
	size_t i;
	if (len > KHEP_TEXT_MAX) {
		return KHEP_ESHORT;
	}
	for (i = 0; i < len; i++) {
		m->text[i] = (char)buf[i];
	}
	m->text[len] = '\0';
	m->len = (uint8_t)len;
	return 0;
}

/* ---- table lookups (proto.c) ---- */

/* Seed of message id, or -1 when the id is not in the table. */
int khep_msg_seed(uint8_t id);
/* Whether len is a valid payload length for a known id (TEXT: 0..48). */
bool khep_msg_len_ok(uint8_t id, uint8_t len);
/* Direction of a known id (KHEP_DIR_*), or 0 when unknown. */
int khep_msg_dir(uint8_t id);
/* Upper-case name of a known id ("TELEMETRY"), or NULL when unknown. */
const char *khep_msg_name(uint8_t id);

/* ---- CRC-16/MCRF4XX (crc16.c) ---- */

#define KHEP_CRC16_INIT 0xFFFFu
/* Fold one byte into a running CRC. */
uint16_t khep_crc16_byte(uint16_t crc, uint8_t byte);
/* CRC over len bytes starting from crc (pass KHEP_CRC16_INIT to begin). */
uint16_t khep_crc16(uint16_t crc, const uint8_t *buf, size_t len);

/* ---- framing (frame.c) ---- */

/* One decoded frame; payload holds len valid bytes. */
struct khep_frame {
	uint8_t id;  /* enum khep_msg_id */
	uint8_t seq; /* sender's frame counter */
	uint8_t len; /* payload bytes */
	uint8_t payload[KHEP_MAX_PAYLOAD];
	uint8_t crc[2]; /* CRC bytes as received, low first */
};

/*
 * Encode a frame into out (cap bytes). Returns the frame length
 * (len + KHEP_FRAME_OVERHEAD), or KHEP_ESHORT if cap is too small, or
 * KHEP_EINVAL if id is unknown or len is invalid for it.
 */
KHEP_MUST_CHECK int khep_frame_encode(uint8_t *out, size_t cap, uint8_t id, uint8_t seq,
                                      const uint8_t *payload, uint8_t len);

/*
 * Write the bytes of a received frame as they were on the wire (marker,
 * header, payload and the CRC bytes the parser checked) into out (cap
 * bytes). Returns len + KHEP_FRAME_OVERHEAD, or KHEP_ESHORT if cap is too
 * small. For logging what arrived; khep_frame_encode makes new frames.
 */
KHEP_MUST_CHECK int khep_frame_wire(const struct khep_frame *f, uint8_t *out, size_t cap);

/*
 * Read one whole frame back from its n wire bytes (a logged frame): fills
 * *f with id, seq, len, payload and CRC bytes. Returns 0, or KHEP_EINVAL
 * when the bytes are not one frame (no marker, a length above
 * KHEP_MAX_PAYLOAD, or n != len + KHEP_FRAME_OVERHEAD). The CRC is not
 * checked: the bytes were checked by the parser when they arrived.
 */
KHEP_MUST_CHECK int khep_frame_from_wire(struct khep_frame *f, const uint8_t *wire, size_t n);

enum khep_parse {
	KHEP_PARSE_MORE = 0,    /* nothing complete yet */
	KHEP_PARSE_FRAME = 1,   /* *out holds a valid frame */
	KHEP_PARSE_BAD_CRC = 2, /* a frame was rejected: checksum */
	KHEP_PARSE_BAD_LEN = 3, /* a header was rejected: length */
	KHEP_PARSE_UNKNOWN = 4, /* a header was rejected: unknown id */
};

/*
 * Parser state, owned by the caller (zero it with khep_parser_init). The
 * counters only grow; rx_skipped counts bytes discarded while hunting for
 * a start marker, including the marker of every rejected frame.
 */
struct khep_parser {
	uint8_t buf[KHEP_MAX_FRAME]; /* bytes of the frame being assembled */
	uint8_t n;                   /* bytes held in buf */
	uint8_t last_seq;            /* seq of the last good frame */
	bool have_seq;               /* last_seq is valid */
	uint32_t rx_ok;              /* frames delivered */
	uint32_t rx_bad_crc;         /* frames rejected for their checksum */
	uint32_t rx_bad_len;         /* headers rejected for their length */
	uint32_t rx_unknown_id;      /* headers rejected for their id */
	uint32_t rx_seq_gaps;        /* frames missing between good ones */
	uint32_t rx_skipped;         /* bytes discarded */
};

void khep_parser_init(struct khep_parser *p);

/*
 * Feed one byte. Returns KHEP_PARSE_FRAME with *out filled when a valid
 * frame completes; a rejection code when this byte completed a rejected
 * frame (counters moved, the buffered bytes are rescanned); otherwise
 * KHEP_PARSE_MORE. Bytes of a rejected frame are rescanned, so a valid
 * frame may already be complete inside them: after every call that does
 * not return KHEP_PARSE_MORE, call khep_parse_resume() until it does.
 * Safe on any byte sequence; never reads beyond its buffer.
 */
enum khep_parse khep_parse_byte(struct khep_parser *p, uint8_t byte, struct khep_frame *out);

/* Continue with bytes already buffered; same results as khep_parse_byte. */
enum khep_parse khep_parse_resume(struct khep_parser *p, struct khep_frame *out);

/*
 * Convenience: feed len bytes, calling on_frame for every valid frame in
 * order. Returns the number of frames delivered.
 */
size_t khep_parse_buffer(struct khep_parser *p, const uint8_t *data, size_t len,
                         void (*on_frame)(const struct khep_frame *f, void *ctx), void *ctx);

#ifdef __cplusplus
}
#endif

#endif /* KHEP_PROTO_H */
