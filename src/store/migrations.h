// The run store's schema as numbered migration steps. `schema_version` holds the number
// of the last step applied; opening a store applies the missing ones in order, each in
// its own transaction, so an older database is upgraded in place without losing rows.
#pragma once

#include "store/sqlite.h"

namespace gwrl::store {

int latest_schema_version();
// The version recorded in `db` (0 for an empty database).
int schema_version(Database& db);
// Applies the steps after the current version up to `target` (default: the latest).
// Refuses a database newer than this program understands.
void migrate(Database& db, int target = -1);

}  // namespace gwrl::store
