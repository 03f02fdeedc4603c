"""`radarmap gui`: a browser GUI for the sensor and the map (docs/gui.md).

    gui = GuiApp(ReplaySource("run.mcap"))       # or LiveSource("127.0.0.1:50051")
    serve(gui, port=8050)                        # http://127.0.0.1:8050/

Modules: app (Starlette app, origin guard, serve), sources (live client, log
replay), state (map building, waterfall ring, messages), recorder (MCAP).
The page is plain ES modules in static/, no build step.
"""
