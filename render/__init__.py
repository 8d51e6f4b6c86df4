"""Vertex arrays -> images (Mitsuba); images -> composites, stills and video (OIIO, ffmpeg)."""
