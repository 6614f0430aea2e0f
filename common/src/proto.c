/* Table lookups generated from the message table in proto.h. */
#include "khep/proto.h"

int khep_msg_seed(uint8_t id)
{
	switch (id) {
#define KHEP_X_SEED(id_, NAME, name, dir, len, seed) \
	case id_:                                    \
		return seed;
		KHEP_MSGS(KHEP_X_SEED)
#undef KHEP_X_SEED
	default:
		return -1;
	}
}

bool khep_msg_len_ok(uint8_t id, uint8_t len)
{
	if (id == KHEP_MSG_TEXT) {
		return len <= KHEP_TEXT_MAX;
	}
	switch (id) {
#define KHEP_X_LENOK(id_, NAME, name, dir, len_, seed) \
	case id_:                                      \
		return len == (len_);
		KHEP_FIXED_MSGS(KHEP_X_LENOK)
#undef KHEP_X_LENOK
	default:
		return false;
	}
}

int khep_msg_dir(uint8_t id)
{
	switch (id) {
#define KHEP_X_DIR(id_, NAME, name, dir, len, seed) \
	case id_:                                   \
		return dir;
		KHEP_MSGS(KHEP_X_DIR)
#undef KHEP_X_DIR
	default:
		return 0;
	}
}

const char *khep_msg_name(uint8_t id)
{
	switch (id) {
#define KHEP_X_NAME(id_, NAME, name, dir, len, seed) \
	case id_:                                    \
		return #NAME;
		KHEP_MSGS(KHEP_X_NAME)
#undef KHEP_X_NAME
	default:
		return NULL;
	}
}
