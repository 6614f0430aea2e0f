/*
 * Frame encoder and a byte-at-a-time parser that resynchronises by
 * rescanning: when a frame is rejected, only its start marker is dropped and
 * the bytes after it are examined again, so a valid frame hidden behind
 * garbage that looked like a header is still found.
 */
#include "khep/proto.h"

int khep_frame_encode(uint8_t *out, size_t cap, uint8_t id, uint8_t seq, const uint8_t *payload,
                      uint8_t len)
{
	int seed = khep_msg_seed(id);
	uint16_t crc;
	size_t i;

	if (seed < 0 || !khep_msg_len_ok(id, len)) {
		return KHEP_EINVAL;
	}
	if (cap < (size_t)len + KHEP_FRAME_OVERHEAD) {
		return KHEP_ESHORT;
	}
	out[0] = KHEP_SOF;
	out[1] = len;
	out[2] = seq;
	out[3] = id;
	for (i = 0; i < len; i++) {
		out[4 + i] = payload[i];
	}
	crc = khep_crc16(KHEP_CRC16_INIT, out + 1, (size_t)len + 3);
	crc = khep_crc16_byte(crc, (uint8_t)seed);
	out[4 + len] = (uint8_t)crc;
	out[5 + len] = (uint8_t)(crc >> 8);
	return (int)len + (int)KHEP_FRAME_OVERHEAD;
}

int khep_frame_wire(const struct khep_frame *f, uint8_t *out, size_t cap)
{
	size_t i;

	if (cap < (size_t)f->len + KHEP_FRAME_OVERHEAD) {
		return KHEP_ESHORT;
	}
	out[0] = KHEP_SOF;
	out[1] = f->len;
	out[2] = f->seq;
	out[3] = f->id;
	for (i = 0; i < f->len; i++) {
		out[4 + i] = f->payload[i];
	}
	out[4 + f->len] = f->crc[0];
	out[5 + f->len] = f->crc[1];
	return (int)f->len + (int)KHEP_FRAME_OVERHEAD;
}

int khep_frame_from_wire(struct khep_frame *f, const uint8_t *wire, size_t n)
{
	uint8_t len;
	uint8_t i;

	if (n < KHEP_FRAME_OVERHEAD || wire[0] != KHEP_SOF) {
		return KHEP_EINVAL;
	}
	len = wire[1];
	if (len > KHEP_MAX_PAYLOAD || n != (size_t)len + KHEP_FRAME_OVERHEAD) {
		return KHEP_EINVAL;
	}
	f->len = len;
	f->seq = wire[2];
	f->id = wire[3];
	for (i = 0; i < len; i++) {
		f->payload[i] = wire[4 + i];
	}
	f->crc[0] = wire[4 + len];
	f->crc[1] = wire[5 + len];
	return 0;
}

void khep_parser_init(struct khep_parser *p)
{
	size_t i;

	for (i = 0; i < sizeof(*p); i++) {
		((uint8_t *)p)[i] = 0;
	}
}

/* Remove the first k buffered bytes (k <= n). */
static void parser_shift(struct khep_parser *p, uint8_t k)
{
	uint8_t i;

	for (i = k; i < p->n; i++) {
		p->buf[i - k] = p->buf[i];
	}
	p->n = (uint8_t)(p->n - k);
}

/* Discard the first k buffered bytes and any before the next marker; count them. */
static void parser_drop(struct khep_parser *p, uint8_t k)
{
	while (k < p->n && p->buf[k] != KHEP_SOF) {
		k++;
	}
	p->rx_skipped += k;
	parser_shift(p, k);
}

static void parser_deliver(struct khep_parser *p, struct khep_frame *out)
{
	uint8_t len = p->buf[1];
	uint8_t i;

	out->len = len;
	out->seq = p->buf[2];
	out->id = p->buf[3];
	for (i = 0; i < len; i++) {
		out->payload[i] = p->buf[4 + i];
	}
	out->crc[0] = p->buf[4 + len];
	out->crc[1] = p->buf[5 + len];
	if (p->have_seq) {
		p->rx_seq_gaps += (uint8_t)(out->seq - p->last_seq - 1u);
	}
	p->last_seq = out->seq;
	p->have_seq = true;
	p->rx_ok++;
	/* Keep any bytes after the frame (possible only after a rescan). */
	parser_shift(p, (uint8_t)(len + KHEP_FRAME_OVERHEAD));
	parser_drop(p, 0);
}

/*
 * Examine the buffer from its start. Returns FRAME, a rejection (one marker
 * dropped), or MORE when the buffer holds an incomplete but plausible frame.
 */
static enum khep_parse parser_step(struct khep_parser *p, struct khep_frame *out)
{
	uint8_t len;
	uint8_t id;
	int seed;
	uint16_t crc;
	size_t total;

	if (p->n > 0 && p->buf[0] != KHEP_SOF) {
		parser_drop(p, 0);
	}
	if (p->n < 2) {
		return KHEP_PARSE_MORE;
	}
	len = p->buf[1];
	if (len > KHEP_MAX_PAYLOAD) {
		p->rx_bad_len++;
		parser_drop(p, 1);
		return KHEP_PARSE_BAD_LEN;
	}
	if (p->n < 4) {
		return KHEP_PARSE_MORE;
	}
	id = p->buf[3];
	seed = khep_msg_seed(id);
	if (seed < 0) {
		p->rx_unknown_id++;
		parser_drop(p, 1);
		return KHEP_PARSE_UNKNOWN;
	}
	if (!khep_msg_len_ok(id, len)) {
		p->rx_bad_len++;
		parser_drop(p, 1);
		return KHEP_PARSE_BAD_LEN;
	}
	total = (size_t)len + KHEP_FRAME_OVERHEAD;
	if (p->n < total) {
		return KHEP_PARSE_MORE;
	}
	crc = khep_crc16(KHEP_CRC16_INIT, p->buf + 1, (size_t)len + 3);
	crc = khep_crc16_byte(crc, (uint8_t)seed);
	if (p->buf[4 + len] != (uint8_t)crc || p->buf[5 + len] != (uint8_t)(crc >> 8)) {
		p->rx_bad_crc++;
		parser_drop(p, 1);
		return KHEP_PARSE_BAD_CRC;
	}
	parser_deliver(p, out);
	return KHEP_PARSE_FRAME;
}

enum khep_parse khep_parse_resume(struct khep_parser *p, struct khep_frame *out)
{
	return parser_step(p, out);
}

enum khep_parse khep_parse_byte(struct khep_parser *p, uint8_t byte, struct khep_frame *out)
{
	if (p->n == 0 && byte != KHEP_SOF) {
		p->rx_skipped++;
		return KHEP_PARSE_MORE;
	}
	/* parser_step never leaves a full buffer behind, so there is room. */
	p->buf[p->n++] = byte;
	return parser_step(p, out);
}

size_t khep_parse_buffer(struct khep_parser *p, const uint8_t *data, size_t len,
                         void (*on_frame)(const struct khep_frame *f, void *ctx), void *ctx)
{
	struct khep_frame f;
	enum khep_parse r;
	size_t delivered = 0;
	size_t i;

	for (i = 0; i < len; i++) {
		r = khep_parse_byte(p, data[i], &f);
		while (r != KHEP_PARSE_MORE) {
			if (r == KHEP_PARSE_FRAME) {
				delivered++;
				on_frame(&f, ctx);
			}
			r = khep_parse_resume(p, &f);
		}
	}
	return delivered;
}
