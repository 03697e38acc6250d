/* The size-measurement image's main: runs the real main loop, so the linker keeps the whole core. */
#include "app.h"

static app_t app;

int main(void)
{
    ws_params_t params;
    ws_params_default(&params);
    app_init(&app, &params);
    for (;;) {
        app_poll(&app);
    }
}
