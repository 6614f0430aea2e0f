/*
 * fw_harness: see fw_harness.h.
 */
#include "fw_harness.h"

void fwh_boot(struct fwh *h, uint32_t t0_ms)
{
	fwh_boot_counts(h, t0_ms, 0, 0);
}

void fwh_boot_counts(struct fwh *h, uint32_t t0_ms, int32_t left_pulses, int32_t right_pulses)
{
	hal_fake_reset();
	hal_fake_set_millis(t0_ms);
	hal_fake_set_encoders(left_pulses, right_pulses);
	h->host_seq = 0;
	h->plant = false;
	h->plant_next_ms = t0_ms + 10u;
	h->tx_pos = 0;
	h->tx_pending = false;
	khep_parser_init(&h->tx_parser);
	fw_init(&h->fw);
	fw_step(&h->fw);
}

uint8_t fwh_send(struct fwh *h, uint8_t id, const uint8_t *payload, uint8_t len)
{
	uint8_t frame[KHEP_MAX_FRAME];
	uint8_t seq = h->host_seq++;
	int n = khep_frame_encode(frame, sizeof(frame), id, seq, payload, len);

	if (n > 0) {
		(void)hal_fake_rx_inject(frame, (size_t)n);
	}
	return seq;
}

void fwh_send_raw(const uint8_t *bytes, size_t len)
{
	(void)hal_fake_rx_inject(bytes, len);
}

uint8_t fwh_set_speed(struct fwh *h, int16_t left, int16_t right)
{
	struct khep_set_speed m;
	uint8_t buf[KHEP_SET_SPEED_LEN];

	m.left = left;
	m.right = right;
	return fwh_send(h, KHEP_MSG_SET_SPEED, buf, (uint8_t)khep_set_speed_pack(&m, buf));
}

uint8_t fwh_request(struct fwh *h, uint8_t what)
{
	struct khep_request m;
	uint8_t buf[KHEP_REQUEST_LEN];

	m.what = what;
	return fwh_send(h, KHEP_MSG_REQUEST, buf, (uint8_t)khep_request_pack(&m, buf));
}

uint8_t fwh_set_stream(struct fwh *h, uint16_t period_ms, uint8_t flags, uint8_t ambient_every)
{
	struct khep_set_stream m;
	uint8_t buf[KHEP_SET_STREAM_LEN];

	m.period_ms = period_ms;
	m.flags = flags;
	m.ambient_every = ambient_every;
	return fwh_send(h, KHEP_MSG_SET_STREAM, buf, (uint8_t)khep_set_stream_pack(&m, buf));
}

void fwh_step(struct fwh *h)
{
	fw_step(&h->fw);
}

void fwh_run(struct fwh *h, uint32_t ms, uint32_t step_ms)
{
	uint32_t done = 0;

	if (step_ms == 0) {
		step_ms = 1;
	}
	while (done < ms) {
		uint32_t dt = ms - done < step_ms ? ms - done : step_ms;

		hal_fake_advance_ms(dt);
		done += dt;
		while (h->plant && (uint32_t)(hal_millis() - h->plant_next_ms) < 0x80000000u) {
			struct hal_fake_wheel_cmd w = hal_fake_wheel_last();

			hal_fake_add_encoders(w.left, w.right);
			h->plant_next_ms += 10u;
		}
		fw_step(&h->fw);
	}
}

bool fwh_next(struct fwh *h, struct khep_frame *f, unsigned *bad)
{
	const uint8_t *tx = hal_fake_tx_data();

	for (;;) {
		enum khep_parse r;

		if (h->tx_pending) {
			r = khep_parse_resume(&h->tx_parser, f);
		} else if (h->tx_pos < hal_fake_tx_len()) {
			r = khep_parse_byte(&h->tx_parser, tx[h->tx_pos++], f);
		} else {
			return false;
		}
		/* After anything but MORE the parser may hold more frames. */
		h->tx_pending = r != KHEP_PARSE_MORE;
		if (r == KHEP_PARSE_FRAME) {
			return true;
		}
		if (r != KHEP_PARSE_MORE && bad) {
			(*bad)++;
		}
	}
}

void fwh_skip_all(struct fwh *h)
{
	struct khep_frame f;

	while (fwh_next(h, &f, NULL)) {
	}
}

size_t fwh_collect(struct fwh *h, uint8_t id, struct khep_frame *out, size_t cap)
{
	struct khep_frame f;
	size_t n = 0;

	while (fwh_next(h, &f, NULL)) {
		if (id != 0 && f.id != id) {
			continue;
		}
		if (n < cap) {
			out[n] = f;
		}
		n++;
	}
	return n;
}

size_t fwh_count(struct fwh *h, uint8_t id)
{
	return fwh_collect(h, id, NULL, 0);
}
