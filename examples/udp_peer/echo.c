/* A UDP echo peer in C for cosim's udp_out / udp_in (blocks/udp.py).

   Datagram, little endian: uint64 sequence number, float64 time stamp (s), n float64 values
   (struct '<Qd' + 'd' * n, 16 + 8 n bytes). Each datagram received on 127.0.0.1:LISTEN is sent
   back to 127.0.0.1:SEND with the same sequence number and time stamp and its values times
   GAIN, for SECONDS seconds (a receive timeout of 50 ms keeps it responsive to its end).

   gcc -O2 -o echo examples/udp_peer/echo.c && ./echo LISTEN SEND GAIN SECONDS
   (this file assumes a little-endian host, as x86-64 and arm64 Linux are) */
#include <arpa/inet.h>
#include <netinet/in.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int main(int argc, char **argv) {
    if (argc != 5) {
        fprintf(stderr, "usage: %s LISTEN_PORT SEND_PORT GAIN SECONDS\n", argv[0]);
        return 2;
    }
    int listen_port = atoi(argv[1]), send_port = atoi(argv[2]);
    double gain = atof(argv[3]), seconds = atof(argv[4]);
    int s = socket(AF_INET, SOCK_DGRAM, 0);
    if (s < 0) { perror("socket"); return 1; }
    struct sockaddr_in me = {0}, peer = {0};
    me.sin_family = peer.sin_family = AF_INET;
    me.sin_addr.s_addr = peer.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    me.sin_port = htons((uint16_t)listen_port);
    peer.sin_port = htons((uint16_t)send_port);
    if (bind(s, (struct sockaddr *)&me, sizeof me) < 0) { perror("bind"); return 1; }
    struct timeval tv = {0, 50000};
    setsockopt(s, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    unsigned char buf[16 + 8 * 512];
    long echoed = 0, bad = 0;
    double end = now() + seconds;
    while (now() < end) {
        ssize_t len = recv(s, buf, sizeof buf, 0);
        if (len < 0) continue; /* the timeout: check the clock */
        if (len < 16 || (len - 16) % 8 != 0) { bad++; continue; }
        size_t n = (size_t)(len - 16) / 8;
        for (size_t i = 0; i < n; i++) {
            double v;
            memcpy(&v, buf + 16 + 8 * i, 8);
            v = gain * v;
            memcpy(buf + 16 + 8 * i, &v, 8);
        }
        sendto(s, buf, (size_t)len, 0, (struct sockaddr *)&peer, sizeof peer);
        echoed++;
    }
    printf("echo: %ld datagrams echoed, %ld bad\n", echoed, bad);
    close(s);
    return 0;
}
