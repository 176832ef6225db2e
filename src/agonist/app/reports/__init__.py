"""What a run shows: the figures (``figures``), the videos (``video``), the self-contained
report.html (``html_report``, with ``markdown_html``) and the docs pages (``docs_pages``)."""
