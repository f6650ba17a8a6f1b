SELECT json_object('a', 1), printf('%.17g', 0.1), hex(randomblob(8)), 9007199254740993, 1e308 * 10;
