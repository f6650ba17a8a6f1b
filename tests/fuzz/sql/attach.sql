ATTACH 'other.db' AS o; CREATE TABLE o.t(x);
