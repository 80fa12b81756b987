#include <cstdio>
int main() { std::puts("innermouth-bench"); return 0; }
