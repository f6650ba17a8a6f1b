local p = io.popen("true")
