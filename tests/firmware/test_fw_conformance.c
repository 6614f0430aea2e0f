/*
 * Firmware conformance: scripted sessions run the core on hal/fake and the
 * TX byte stream must equal the checked-in fixtures in
 * tests/fixtures/firmware/ byte for byte. Portable (khep_check, no CMocka):
 * the same program and the same fixture files run on x86-64 and, built for
 * m68k-linux, under qemu-m68k, which proves the core is byte-exact on the
 * robot's byte order and alignment.
 *
 *   test_fw_conformance                 compare with fixtures/firmware/ (cwd tests/)
 *   test_fw_conformance --dir DIR       compare with DIR/
 *   test_fw_conformance --write DIR     (re)generate DIR/<session>.bin
 */
#include <stdio.h>
#include <string.h>

#include "fw_harness.h"
#include "khep_check.h"

static struct fwh h;
static uint8_t want[HAL_FAKE_TX_BYTES];

static const char *fixture_dir = "fixtures/firmware";
static const char *write_dir;

static void send_led(uint8_t led, uint8_t action)
{
	struct khep_led m;
	uint8_t buf[KHEP_LED_LEN];

	m.led = led;
	m.action = action;
	(void)fwh_send(&h, KHEP_MSG_LED, buf, (uint8_t)khep_led_pack(&m, buf));
}

static void send_ping(uint32_t token)
{
	struct khep_ping m;
	uint8_t buf[KHEP_PING_LEN];

	m.token = token;
	(void)fwh_send(&h, KHEP_MSG_PING, buf, (uint8_t)khep_ping_pack(&m, buf));
}

static void send_reset(int32_t x_um, int32_t y_um, uint16_t heading)
{
	struct khep_reset_odometry m;
	uint8_t buf[KHEP_RESET_ODOMETRY_LEN];

	m.x_um = x_um;
	m.y_um = y_um;
	m.heading = heading;
	(void)fwh_send(&h, KHEP_MSG_RESET_ODOMETRY, buf,
	               (uint8_t)khep_reset_odometry_pack(&m, buf));
}

static void send_config(uint32_t base_um, uint32_t pulse_nm, uint16_t wd_ms, uint16_t vmax,
                        uint16_t amax)
{
	struct khep_set_config m;
	uint8_t buf[KHEP_SET_CONFIG_LEN];

	m.wheel_base_um = base_um;
	m.pulse_nm = pulse_nm;
	m.watchdog_ms = wd_ms;
	m.speed_max = vmax;
	m.accel_max = amax;
	(void)fwh_send(&h, KHEP_MSG_SET_CONFIG, buf, (uint8_t)khep_set_config_pack(&m, buf));
}

static void set_sensors(uint16_t base)
{
	uint16_t ir[KHEP_IR_COUNT];
	uint16_t amb[KHEP_IR_COUNT];
	unsigned i;

	for (i = 0; i < KHEP_IR_COUNT; i++) {
		ir[i] = (uint16_t)((base + 97u * i) % 1024u);
		amb[i] = (uint16_t)(500u - (base / 4u + 13u * i) % 450u);
	}
	hal_fake_set_ir(ir);
	hal_fake_set_ambient(amb);
}

/* Boot and an idle second: HELLO, INFO, TELEMETRY + AMBIENT cadence, watchdog unarmed. */
static void session_boot(void)
{
	uint32_t ms;

	fwh_boot(&h, 0);
	for (ms = 0; ms < 1000; ms += 10) {
		set_sensors((uint16_t)ms);
		fwh_run(&h, 10, 5);
	}
}

/*
 * A drive with the plant on: ramps, a clamped set point, a spin, odometry
 * reset, run-time geometry, stream changes, every request, LED, PING, a
 * self-test, garbage and a misdirected frame, and finally the watchdog.
 */
static void session_drive(void)
{
	static const uint8_t garbage[] = {0xAA, 0x41, 0x00, 0x13, 0x55, 0xAA, 0x02,
	                                  0x07, 0x22, 0x00, 0x00, 0x99, 0x98};
	uint8_t fake_hello[KHEP_HELLO_LEN] = {1, 0, 0, 1};
	struct khep_self_test st = {1};
	uint8_t buf[KHEP_SELF_TEST_LEN];
	uint32_t ms;

	fwh_boot_counts(&h, 250000, 2147483000, -2147483000);
	h.plant = true;
	fwh_run(&h, 40, 1);
	(void)fwh_set_speed(&h, 60, 60);
	fwh_run(&h, 300, 1);
	(void)fwh_set_speed(&h, 300, -300); /* clamped to 127 */
	for (ms = 0; ms < 400; ms += 20) {
		set_sensors((uint16_t)(ms * 3u));
		fwh_run(&h, 20, 2);
	}
	send_reset(-100000, 250000, 0x4000);
	(void)fwh_set_speed(&h, -20, 45);
	fwh_run(&h, 200, 1);
	send_config(56000, 83333, 300, 100, 20);
	(void)fwh_set_stream(&h, 30, KHEP_STREAM_TELEMETRY | KHEP_STREAM_AMBIENT, 3);
	fwh_run(&h, 250, 1);
	(void)fwh_request(&h, KHEP_REQUEST_HELLO);
	(void)fwh_request(&h, KHEP_REQUEST_AMBIENT);
	(void)fwh_request(&h, KHEP_REQUEST_STATS);
	(void)fwh_request(&h, 7); /* NACK RANGE */
	send_led(0, KHEP_LED_ON);
	send_led(1, KHEP_LED_TOGGLE);
	send_led(2, KHEP_LED_ON); /* NACK RANGE */
	send_ping(0x0BADF00Du);
	fwh_run(&h, 100, 1);
	hal_fake_set_self_test_lines(6);
	(void)fwh_send(&h, KHEP_MSG_SELF_TEST, buf, (uint8_t)khep_self_test_pack(&st, buf));
	fwh_send_raw(garbage, sizeof(garbage));
	(void)fwh_send(&h, KHEP_MSG_HELLO, fake_hello, KHEP_HELLO_LEN); /* NACK UNSUPPORTED */
	(void)fwh_set_stream(&h, 15, KHEP_STREAM_TELEMETRY, 0);         /* NACK RANGE */
	fwh_run(&h, 100, 3);
	(void)fwh_set_stream(&h, 20, KHEP_STREAM_TELEMETRY | KHEP_STREAM_AMBIENT, 5);
	(void)fwh_set_speed(&h, 90, 90);
	fwh_run(&h, 700, 1); /* the 300 ms watchdog trips */
	(void)fwh_request(&h, KHEP_REQUEST_STATS);
	fwh_run(&h, 100, 1);
}

/* A slow, then stalled, then returning link: partial writes and whole-frame drops. */
static void session_link(void)
{
	fwh_boot(&h, 77);
	set_sensors(321);
	hal_fake_set_tx_capacity(5);
	fwh_run(&h, 300, 1);
	hal_fake_set_tx_capacity(1);
	fwh_run(&h, 300, 1);
	hal_fake_set_tx_capacity(0);
	(void)fwh_set_speed(&h, 10, -10);
	fwh_run(&h, 400, 1);
	hal_fake_set_tx_capacity(HAL_FAKE_TX_UNLIMITED);
	(void)fwh_request(&h, KHEP_REQUEST_STATS);
	fwh_run(&h, 200, 1);
	(void)fw_text(&h.fw, "link back");
	fwh_run(&h, 10, 1);
}

struct session {
	const char *name;
	void (*run)(void);
};

static const struct session sessions[] = {
        {"boot", session_boot},
        {"drive", session_drive},
        {"link", session_link},
};

static void path_of(char *out, size_t cap, const char *dir, const char *name)
{
	(void)snprintf(out, cap, "%s/%s.bin", dir, name);
}

/* Checks that hold for every session whatever the fixture says. */
static void check_stream_sane(void)
{
	struct khep_frame f;
	unsigned bad = 0;
	unsigned n = 0;

	h.tx_pos = 0;
	h.tx_pending = false;
	khep_parser_init(&h.tx_parser);
	while (fwh_next(&h, &f, &bad)) {
		KCHECK(khep_msg_dir(f.id) == KHEP_DIR_R2H);
		n++;
	}
	KCHECK_EQ_U(bad, 0);
	KCHECK(n > 10);
	KCHECK_EQ_U(hal_fake_tx_lost(), 0);
}

static void run_session(const struct session *s)
{
	char path[512];
	FILE *fp;
	size_t got = hal_fake_tx_len();
	size_t n;
	size_t i;

	s->run();
	got = hal_fake_tx_len();
	check_stream_sane();
	if (write_dir) {
		path_of(path, sizeof(path), write_dir, s->name);
		fp = fopen(path, "wb");
		KCHECK(fp != NULL);
		if (fp) {
			KCHECK_EQ_U(fwrite(hal_fake_tx_data(), 1, got, fp), got);
			KCHECK(fclose(fp) == 0);
		}
		printf("  wrote %s (%lu bytes)\n", path, (unsigned long)got);
		return;
	}
	path_of(path, sizeof(path), fixture_dir, s->name);
	fp = fopen(path, "rb");
	if (!fp) {
		printf("  cannot open %s (generate with --write)\n", path);
		KCHECK(fp != NULL);
		return;
	}
	n = fread(want, 1, sizeof(want), fp);
	(void)fclose(fp);
	KCHECK_EQ_U(got, n);
	for (i = 0; i < n && i < got; i++) {
		if (hal_fake_tx_data()[i] != want[i]) {
			printf("  %s: first difference at byte %lu: 0x%02x, fixture 0x%02x\n",
			       s->name, (unsigned long)i, hal_fake_tx_data()[i], want[i]);
			KCHECK(hal_fake_tx_data()[i] == want[i]);
			break;
		}
	}
	printf("  %s: %lu bytes %s\n", s->name, (unsigned long)got,
	       kcheck_failures ? "DIFFER" : "match the fixture");
}

static void test_session_boot(void)
{
	run_session(&sessions[0]);
}

static void test_session_drive(void)
{
	run_session(&sessions[1]);
}

static void test_session_link(void)
{
	run_session(&sessions[2]);
}

int main(int argc, char **argv)
{
	static const struct kcheck_case cases[] = {
	        KCASE(test_session_boot),
	        KCASE(test_session_drive),
	        KCASE(test_session_link),
	};
	int i;

	for (i = 1; i < argc; i++) {
		if (strcmp(argv[i], "--write") == 0 && i + 1 < argc) {
			write_dir = argv[++i];
		} else if (strcmp(argv[i], "--dir") == 0 && i + 1 < argc) {
			fixture_dir = argv[++i];
		} else {
			printf("usage: %s [--dir DIR | --write DIR]\n", argv[0]);
			return 2;
		}
	}
	printf("sizeof(struct fw) = %lu bytes (TX ring %u, parser %lu, odometry %lu)\n",
	       (unsigned long)sizeof(struct fw), FW_TX_RING_BYTES,
	       (unsigned long)sizeof(struct khep_parser), (unsigned long)sizeof(struct fw_odom));
	return kcheck_run("test_fw_conformance", cases, KCHECK_COUNT(cases));
}
