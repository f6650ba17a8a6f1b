local G = require "_G"
G.dofile "/etc/passwd"
