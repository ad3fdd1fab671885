from crushsim.cli import app

app()
