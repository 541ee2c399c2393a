// Anchor source for the tests precompiled header (main.cpp cannot use it).
