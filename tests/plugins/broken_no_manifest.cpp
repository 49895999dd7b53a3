// A shared object that is not an amflow plugin: no manifest symbol.
extern "C" int amflow_broken_no_manifest_marker() { return 42; }
