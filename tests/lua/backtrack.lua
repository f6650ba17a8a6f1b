-- One long C call: a backtracking pattern that no instruction hook sees the end of.
string.find(("a"):rep(200), ("a-"):rep(12) .. "b")
