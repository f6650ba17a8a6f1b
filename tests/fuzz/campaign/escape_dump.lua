local dump = string.dump(print)
