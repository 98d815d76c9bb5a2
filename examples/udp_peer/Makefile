# The C echo peer: make -C examples/udp_peer
echo: echo.c
	$(CC) -O2 -Wall -Wextra -o $@ $<
clean:
	rm -f echo
.PHONY: clean
