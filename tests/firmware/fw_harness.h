/*
 * fw_harness: helpers shared by the firmware unit tests (CMocka) and the
 * portable conformance program (khep_check, also under qemu-m68k). It drives
 * one struct fw on hal/fake: boots it, injects host frames, advances fake
 * time while calling fw_step(), models the wheels as a perfect plant if
 * asked, and decodes the recorded TX bytes back into frames.
 * Portable C99, no CMocka, no allocation.
 */
#ifndef KHEP_FW_HARNESS_H
#define KHEP_FW_HARNESS_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "fw/fw.h"
#include "hal_fake.h"
#include "khep/proto.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Most frames fwh_collect() keeps. */
#define FWH_MAX_FRAMES 2048u

struct fwh {
	struct fw fw;
	uint8_t host_seq;       /* seq of the next host frame */
	bool plant;             /* encoders follow the commanded wheel speeds */
	uint32_t plant_next_ms; /* when the plant moves next (every 10 ms) */
	size_t tx_pos;          /* recorded TX bytes already decoded */
	bool tx_pending;        /* tx_parser may hold a further frame */
	struct khep_parser tx_parser;
};

/* hal_fake_reset(), time t0_ms, fw_init() and one fw_step(). */
void fwh_boot(struct fwh *h, uint32_t t0_ms);
/* The same with the encoder counters at left/right from power on. */
void fwh_boot_counts(struct fwh *h, uint32_t t0_ms, int32_t left_pulses, int32_t right_pulses);

/*
 * Encode a host frame (the next host seq) and inject it into the fake RX.
 * Returns the seq used.
 */
uint8_t fwh_send(struct fwh *h, uint8_t id, const uint8_t *payload, uint8_t len);
/* Inject raw bytes (malformed input). */
void fwh_send_raw(const uint8_t *bytes, size_t len);

/* Typed senders for the common commands. */
uint8_t fwh_set_speed(struct fwh *h, int16_t left, int16_t right);
uint8_t fwh_request(struct fwh *h, uint8_t what);
uint8_t fwh_set_stream(struct fwh *h, uint16_t period_ms, uint8_t flags, uint8_t ambient_every);

/*
 * Advance fake time by ms in steps of step_ms (1 = call fw_step every
 * millisecond), calling fw_step() after every step. With the plant on,
 * every 10 ms of fake time adds the last commanded wheel speeds to the
 * encoder counters (a robot whose speed loop is perfect).
 */
void fwh_run(struct fwh *h, uint32_t ms, uint32_t step_ms);
/* One fw_step() at the current time. */
void fwh_step(struct fwh *h);

/*
 * Decode the next frame of the recorded TX stream. Returns true and fills
 * *f while frames remain. Any rejected byte is a test failure: *bad is
 * incremented (it may be NULL).
 */
bool fwh_next(struct fwh *h, struct khep_frame *f, unsigned *bad);
/* Skip every frame recorded so far. */
void fwh_skip_all(struct fwh *h);
/*
 * Decode all remaining frames; keep those with id (0 = any) in out (up to
 * cap). Returns how many matched (may exceed cap).
 */
size_t fwh_collect(struct fwh *h, uint8_t id, struct khep_frame *out, size_t cap);
/* Count the remaining frames with id (0 = any), consuming all of them. */
size_t fwh_count(struct fwh *h, uint8_t id);

#ifdef __cplusplus
}
#endif

#endif /* KHEP_FW_HARNESS_H */
