"""The LIGGGHTS engine: ``deck`` renders the Jinja templates, ``engine`` launches Debian's binary,
watches it and parses its samples into a TimeSeries."""
