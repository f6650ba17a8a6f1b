PRAGMA table_info(run); PRAGMA user_version; PRAGMA journal_mode; PRAGMA integrity_check;
